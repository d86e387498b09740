import { defineConfig } from "vitest/config";

// The build goes to ../static, which the FastAPI app serves at "/". The API lives on the same origin
// under /api; `npm run dev` proxies it to a backend given by RESETLAB_API (default http://127.0.0.1:8000).
export default defineConfig({
  base: "./",
  build: {
    outDir: "../static",
    emptyOutDir: true,
    target: "es2022",
    sourcemap: false,
  },
  server: {
    proxy: {
      "/api": { target: process.env.RESETLAB_API ?? "http://127.0.0.1:8000", ws: true }, // ws: /api/live
    },
  },
  test: {
    include: ["test/**/*.test.ts"],
    environment: "node",
  },
});
