// A GET /api/presets body shaped like the contract (parameter specs as in backend/resetlab/core/presets.py).
import type { PresetsResponse } from "../src/types";

export const PRESETS: PresetsResponse = {
  params: {
    w_c_rad_s: { value: 942, unit: "rad/s", min: 1, max: 1e5, label: "ω_c, bandwidth (normalisation)" },
    k_p: { value: 3.49, unit: "", min: 1e-6, max: 1e6, label: "k_p, proportional gain" },
    w_i_rad_s: { value: 94.28, unit: "rad/s", min: 1e-3, max: 1e5, label: "ω_i, integrator corner" },
    w_d_rad_s: { value: 188.57, unit: "rad/s", min: 1e-3, max: 1e6, label: "ω_d, lead zero" },
    w_t_rad_s: { value: 4714, unit: "rad/s", min: 1e-3, max: 1e6, label: "ω_t, lead pole" },
    w_f_rad_s: { value: 9428, unit: "rad/s", min: 1e-3, max: 1e6, label: "ω_f, low-pass filter" },
    w_i2_rad_s: { value: 2 * Math.PI * 30, unit: "rad/s", min: 1e-3, max: 1e5, label: "ω_I2" },
    w_b_rad_s: { value: 2 * Math.PI * 0.01, unit: "rad/s", min: 1e-4, max: 1e5, label: "ω_b" },
    w_r_rad_s: { value: 1317, unit: "rad/s", min: 1e-2, max: 1e6, label: "ω_r, CgLp corner" },
    w_f_cglp_rad_s: { value: 9420, unit: "rad/s", min: 1e-2, max: 1e7, label: "ω_f,cglp" },
    gamma: { value: 0, unit: "", min: -0.99, max: 0.99, label: "γ" },
    normalize: { value: true, unit: "", min: null, max: null, label: "bandwidth normalisation" },
  },
  controllers: [
    { id: "pid", name: "PID", structure: null },
    { id: "pi2d", name: "PI²D", structure: null },
    { id: "picid", name: "PI(CI)D", structure: null },
    { id: "c_iblpf", name: "C(IbLPF)", structure: null },
    { id: "c_ibhpf", name: "C(IbHPF)", structure: null },
    { id: "c_lpf", name: "C(LPF)", structure: null },
    { id: "c_hpf", name: "C(HPF)", structure: null },
    { id: "cglp_pi2d", name: "CgLp-PI²D", structure: null },
  ],
  plants: [{ kind: "stage" }],
};
