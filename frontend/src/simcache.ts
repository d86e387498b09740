// Keys of the per-controller cache of simulation results (session/session.ts): while ω_r is dragged only
// CgLp-PI²D changes, and the seven others need no new simulation.
//
// A controller is identified by what the API says it is: its describing function, first higher harmonic and gain
// scale on the analysis grid (bit-identical responses are the same system, e.g. k_p under bandwidth
// normalisation). A result is reused when controller, plant, scenario, sample rate and point budget are the same.

import { perObject } from "./memo";
import type { AnalyzeResult } from "./types";

/** 53-bit string hash (cyrb53): cheap, and collisions on these inputs are not a practical concern. */
export function hashString(text: string, seed = 0): string {
  let h1 = 0xdeadbeef ^ seed;
  let h2 = 0x41c6ce57 ^ seed;
  for (let i = 0; i < text.length; i++) {
    const code = text.charCodeAt(i);
    h1 = Math.imul(h1 ^ code, 2654435761);
    h2 = Math.imul(h2 ^ code, 1597334677);
  }
  h1 = Math.imul(h1 ^ (h1 >>> 16), 2246822507) ^ Math.imul(h2 ^ (h2 >>> 13), 3266489909);
  h2 = Math.imul(h2 ^ (h2 >>> 16), 2246822507) ^ Math.imul(h1 ^ (h1 >>> 13), 3266489909);
  return (4294967296 * (2097151 & h2) + (h1 >>> 0)).toString(36);
}

/** Identity of a controller as analysed (id, gain scale, DF and the lowest HOSIDF sent), remembered per result. */
export const controllerFingerprint = perObject((result: AnalyzeResult): string => {
  const orders = Object.keys(result.hosidf).sort((a, b) => Number(a) - Number(b));
  const harmonic = orders.length ? result.hosidf[orders[0]] : null;
  return result.id + ":" + hashString(JSON.stringify([result.gain_scale, result.df.re, result.df.im, harmonic]));
});
