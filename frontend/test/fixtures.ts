// A GET /api/presets body shaped like the contract (parameter specs as in backend/resetlab/core/presets.py).
import type { AnalyzeResult, Margins, PresetsResponse, SimulationMetrics } from "../src/types";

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
  choices: {
    bandpass_realisation: { value: "filter_first", label: "realisation of the band-pass reset factor",
      options: { integrator_first: "", filter_first: "", reset_with_filter: "", minimal_linear_branch: "" } },
  },
  controllers: [
    { id: "pid", name: "PID", structure: {} },
    { id: "pi2d", name: "PI²D", structure: {} },
    { id: "picid", name: "PI(CI)D", structure: {} },
    { id: "c_iblpf", name: "C(IbLPF)", structure: {} },
    { id: "c_ibhpf", name: "C(IbHPF)", structure: {} },
    { id: "c_lpf", name: "C(LPF)", structure: {} },
    { id: "c_hpf", name: "C(HPF)", structure: {} },
    { id: "cglp_pi2d", name: "CgLp-PI²D", structure: {} },
  ],
  plants: [{ kind: "stage", name: "stage model", num: [5.049e4], den: [1, 3.343, 6984.6], delay_s: 4.848e-4,
    default: true }],
};

/** The margins of a loop without crossovers. */
export const NO_MARGINS: Margins = { crossovers: [], gain_margins: [], peak_sensitivity_db: null,
  peak_sensitivity_freq_hz: null, phase_margin_deg: null };

/** What an analysed result carries besides the fields a test sets. */
export const RESULT_REST: Pick<AnalyzeResult, "harmonic_loops" | "loop_phase_deg" | "sensitivity" | "undefined_points"> = {
  harmonic_loops: {}, loop_phase_deg: null, sensitivity: { re: [], im: [] }, undefined_points: 0 };

export const METRICS: SimulationMetrics = { rms: 0, max: 0, overshoot_pct: null, rise_time_s: null, settling_time_s: null,
  resets: 0, resets_in_window: 0, controller_state_peak: 0, hidden_state_peak: null, hidden_state_ratio: null,
  hidden_state_drift: false };

/** What a closed-loop check point carries besides its frequency, peaks and resets: a converged steady state. */
export const CHECK_POINT_REST = { stable: true, predicted_harmonics: {}, simulated_harmonics: {}, converged: true,
  settled_s: 1, residual: 1e-7, orbit_samples: 100 };
