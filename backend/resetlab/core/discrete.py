"""The sampled loop as it runs on a 10 kHz FPGA: discretisation of controller and plant, and the compiled kernel.

Loop (per sample k, fs = 1/T):
    y_k   = C_p x_p + D_p v(kT^-)                plant output; v is the held input applied just before kT
    y_m   = Q(y_k + n_k)                         measured output: seeded noise, encoder quantisation Q
    e_k   = r_k - y_m                            reference at the summing junction
    x_k   = A_d x_{k-1} + B_t (e_k + e_{k-1})    controller, Tustin (trapezoidal) on the physical state x
    x_r  <- gamma x_r   if e_s changed sign       reset before u is computed (paper eq. 1, A_R), at least
                                                 min_reset_interval_s after the previous reset
    u_k   = C x_k + D e_k
    x_p  <- Phi x_p + G_1 u_{k-d-1} + G_0 u_{k-d} + G_w w_k   plant, exact ZOH with delay (d + eps) T

The reset trigger e_s is e itself, or for a shaped reset e_s = C_s e with the trigger filter's states xs appended to x
and discretised with it (Tustin on its own state): e_s,k = Ct x_k + Dt e_k (Ct = [0, Cs], Dt = Ds). Time
regularisation (``min_reset_interval_s`` = Δ): a sign change of e_s resets only if at least ceil(Δ fs) samples
passed since the previous reset.

The controller is discretised with Tustin written on x itself: python-control's ``c2d(..., "tustin")``
realises the same transfer function but in shifted coordinates, where resetting a state would not be
the reset of x. The plant is discretised exactly (zero-order hold) including its delay with the
fractional part eps handled by the modified z-transform ([Franklin1998], §4.3.4):
G_0 = int_0^{(1-eps)T} e^{As} ds B, G_1 = e^{A(1-eps)T} int_0^{eps T} e^{As} ds B. The model's delay tau is the
loop's total delay; the hold contributes T/2 of it, so the discrete plant carries tau - T/2 and the sampled loop
matches the continuous model (tested: |S| within 1 % up to 150 Hz).
The disturbance w enters at the plant input, held, without the actuation delay.

References
----------
.. [Franklin1998] G. F. Franklin, J. D. Powell, M. L. Workman, "Digital Control of Dynamic Systems", 3rd ed.,
   Addison-Wesley, 1998.
.. [VanLoan1978] C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Transactions on
   Automatic Control 23(3), 395-404, 1978.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import NamedTuple

import numba
import numpy as np
import scipy.linalg as sla

from .blocks import ResetStateSpace
from .errors import ResetLabError
from .plants import Plant

# --------------------------------------------------------------------------------------------
# Discretisation


@dataclass(frozen=True)
class DiscreteController:
    Ad: np.ndarray
    Bt: np.ndarray  # (I - AT/2)^-1 B T/2, multiplies e_k + e_{k-1}
    C: np.ndarray
    D: float
    gamma: np.ndarray  # per state: gamma for reset states, 1.0 for linear ones
    is_reset: np.ndarray
    #: the trigger signal e_s = Ct x + Dt e over all states (the trigger filter's last); None: e_s = e
    Ct: np.ndarray | None = None
    Dt: float = 1.0
    n_trigger: int = 0  # the trigger filter's states, after the controller's own
    hold_samples: int = 0  # time regularisation: samples after a reset during which no other one happens

    @property
    def n_own(self) -> int:
        """The controller's own states (without the trigger filter's)."""
        return self.Ad.shape[0] - self.n_trigger


def hold_samples(min_reset_interval_s: float, fs_hz: float) -> int:
    """ceil(Δ fs): after a reset at sample k the next one can be at k + ceil(Δ fs) at the earliest (0: no hold).
    ResetLabError on ``min_reset_interval_s`` outside [0, 1] s."""
    d = float(min_reset_interval_s)
    if not (np.isfinite(d) and 0.0 <= d <= 1.0):
        raise ResetLabError(
            f"min_reset_interval_s must be in [0, 1] s, got {min_reset_interval_s!r}", "min_reset_interval_s"
        )
    return int(np.ceil(d * fs_hz - 1e-9)) if d > 0 else 0


def _tustin(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    n = A.shape[0]
    M = np.eye(n) - A * T / 2
    return np.linalg.solve(M, np.eye(n) + A * T / 2), np.linalg.solve(M, B * T / 2)


def discretise_controller(sys: ResetStateSpace, fs_hz: float, min_reset_interval_s: float = 0.0) -> DiscreteController:
    """Tustin on the physical state: x_k = (I - AT/2)^-1 [(I + AT/2) x_{k-1} + B T/2 (e_k + e_{k-1})]; a trigger
    filter's states are appended to x (the same rule on its own state, driven by e)."""
    T = 1.0 / fs_hz
    hold = hold_samples(min_reset_interval_s, fs_hz)
    n = sys.n_states
    gamma = np.ones(n)
    is_reset = np.zeros(n, bool)
    for i in sys.reset_indices:
        gamma[i] = sys.reset[i]
        is_reset[i] = True
    if sys.trigger is None:
        Ad, Bt = _tustin(sys.A, sys.B[:, 0], T)
        return DiscreteController(Ad, Bt, sys.C[0].copy(), float(sys.D[0, 0]), gamma, is_reset, hold_samples=hold)
    As, Bs, Cs, Ds = sys.trigger.matrices
    ns = As.shape[0]
    A = np.zeros((n + ns, n + ns))
    A[:n, :n], A[n:, n:] = sys.A, As
    Ad, Bt = _tustin(A, np.concatenate([sys.B[:, 0], Bs[:, 0]]), T)
    C = np.concatenate([sys.C[0], np.zeros(ns)])
    Ct = np.concatenate([np.zeros(n), Cs[0]])
    return DiscreteController(
        Ad,
        Bt,
        C,
        float(sys.D[0, 0]),
        np.concatenate([gamma, np.ones(ns)]),
        np.concatenate([is_reset, np.zeros(ns, bool)]),
        Ct=Ct,
        Dt=float(Ds[0, 0]),
        n_trigger=ns,
        hold_samples=hold,
    )


class DiscretePlant(NamedTuple):
    """The plant sampled with a zero-order hold and its delay (d + eps) T; a NamedTuple, so the kernel takes it whole.

    x_p <- Phi x_p + G1 u_{k-d-1} + G0 u_{k-d} + Gw w_k,  y = C x_p + D v.
    """

    Phi: np.ndarray
    G0: np.ndarray
    G1: np.ndarray
    Gw: np.ndarray
    C: np.ndarray
    D: float
    delay_samples: int  # d
    delay_frac: float  # eps


class ControllerBank(NamedTuple):
    """J discrete controllers (:class:`DiscreteController`) zero-padded to a common state count n, for the kernel."""

    n_states: np.ndarray  # (J,) int64: the states of each controller
    Ad: np.ndarray  # (J, n, n)
    Bt: np.ndarray  # (J, n)
    C: np.ndarray  # (J, n)
    D: np.ndarray  # (J,)
    gamma: np.ndarray  # (J, n): gamma for reset states, 1 for linear ones
    is_reset: np.ndarray  # (J, n) bool
    n_own: np.ndarray  # (J,) int64: the controller's own states (the trigger filter's follow)
    Ct: np.ndarray  # (J, n): e_s = Ct x + Dt e for a triggered controller
    Dt: np.ndarray  # (J,)
    triggered: np.ndarray  # (J,) bool: e_s = Ct x + Dt e (else e_s = e)
    hold: np.ndarray  # (J,) int64: samples after a reset without another one

    def rows(self, sl: slice) -> ControllerBank:
        return ControllerBank(*(a[sl] for a in self))


class Signals(NamedTuple):
    """The kernel's inputs: job j runs scenario ``scenario[j]``, a row of the (S, N) arrays."""

    scenario: np.ndarray  # (J,) int64
    ref: np.ndarray  # (S, N) reference, µm
    dist: np.ndarray  # (S, N) disturbance at the plant input, V
    noise: np.ndarray  # (S, N) measurement noise, µm
    limit: np.ndarray  # (S,) |y| beyond which a run counts as unstable


class Outputs(NamedTuple):
    """The kernel's outputs, written in place; ``e``, ``y``, ``u`` are (J, N) or (J, 0) when not stored."""

    e: np.ndarray
    y: np.ndarray
    u: np.ndarray
    stats: np.ndarray  # (J, 7), see _run_batch
    u_hist: np.ndarray  # (H + N,) scratch: the controller output history of the running job, H = delay + 1
    reset_at: np.ndarray  # (J, N): 1 at the samples where the controller reset, or (J, 0) when not recorded


class LoopState(NamedTuple):
    """The loop's state between two kernel calls, so a run can go on in chunks (read when ``resume``, always written).

    H = ``delay_samples`` + 1 controller outputs are remembered: the plant sees u_{k-d-1} and u_{k-d}.
    """

    xc: np.ndarray  # (J, n) controller states
    xp: np.ndarray  # (J, n_p) plant states
    e_prev: np.ndarray  # (J,) the last error
    w_prev: np.ndarray  # (J,) the last disturbance sample (held at the plant input)
    u_tail: np.ndarray  # (J, H) the last H controller outputs, oldest first
    es_prev: np.ndarray  # (J,) the last trigger signal e_s (e without a trigger filter)
    since_reset: np.ndarray  # (J,) int64: samples since the last reset (SINCE_START before the first)

    @staticmethod
    def zeros(J: int, n: int, dp: DiscretePlant) -> LoopState:
        H = dp.delay_samples + 1
        return LoopState(
            np.zeros((J, n)),
            np.zeros((J, dp.Phi.shape[0])),
            np.zeros(J),
            np.zeros(J),
            np.zeros((J, H)),
            np.zeros(J),
            np.full(J, SINCE_START, np.int64),
        )

    def rows(self, sl) -> LoopState:
        return LoopState(*(a[sl] for a in self))


SINCE_START = 2**62  # "no reset yet": any hold has passed


def _zoh_integrals(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^{Ah}, int_0^h e^{As} ds B) from one matrix exponential of [[A, B], [0, 0]] h ([VanLoan1978])."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A * h
    M[:n, n] = B * h
    E = sla.expm(M)
    return E[:n, :n], E[:n, n]


def discretise_plant(plant: Plant, fs_hz: float) -> DiscretePlant:
    import control

    tf_rational, delay_s = plant.simulation_model()  # raises PlantError for an FRF
    ss = control.ss(tf_rational)
    A, B = np.asarray(ss.A, float), np.asarray(ss.B, float)[:, 0]
    C, D = np.asarray(ss.C, float)[0], float(np.asarray(ss.D)[0, 0])
    T = 1.0 / fs_hz
    delay = max(delay_s - T / 2, 0.0)  # the hold supplies T/2 of the model's delay
    d = int(np.floor(delay / T + 1e-12))
    eps = delay / T - d
    if eps < 1e-12:
        eps = 0.0
    Phi, Gw = _zoh_integrals(A, B, T)
    E0, G0 = _zoh_integrals(A, B, (1 - eps) * T)
    _, Ieps = _zoh_integrals(A, B, eps * T)
    G1 = E0 @ Ieps
    return DiscretePlant(Phi, G0, G1, Gw, C, D, d, eps)


# --------------------------------------------------------------------------------------------
# The compiled kernel


@numba.njit(cache=True, nogil=True)
def _run_batch(bank, plant, signals, out, q_um, k_window, store, carry, resume):
    """Run J jobs (controller j of ``bank`` on scenario ``signals.scenario[j]``) of N samples each; no allocation
    inside the loop. ``q_um``: quantisation step (0: none); ``k_window``: first sample of the metrics window;
    ``store``: write e, y, u to ``out``; ``carry`` (:class:`LoopState`): the state each job starts from when
    ``resume`` (else from rest), and where its final state is written.

    out.stats[j] = (sum e^2 over the window, max |e| over the window, resets, samples run, stable, resets in window,
    peak over the run of the controller state's max-norm ||x_c||_inf, after resets (its own states, not the
    trigger filter's)); ``out.reset_at[j, k]`` = 1 where sample k reset, if recorded.
    """
    nst, Ad, Bt, Cc, Dc, gam, rst, nown, Ct, Dt, trig, hold = bank
    flags = out.reset_at.shape[1] > 0
    Phi, G0, G1, Gw, Cp, Dp, delay = plant.Phi, plant.G0, plant.G1, plant.Gw, plant.C, plant.D, plant.delay_samples
    scn, ref, dist, noise, limit = signals
    e_out, y_out, u_out, stats, u_hist, reset_at = out
    J = Ad.shape[0]
    npl = Phi.shape[0]
    N = ref.shape[1]
    xc = np.zeros(Ad.shape[1])
    xn = np.zeros(Ad.shape[1])
    xp = np.zeros(npl)
    xq = np.zeros(npl)
    H = delay + 1  # u_hist[H + k] is u_k; u_hist[:H] the outputs before this call
    for j in range(J):
        s = scn[j]
        nc = nst[j]
        for i in range(nc):
            xc[i] = carry.xc[j, i] if resume else 0.0
        for i in range(npl):
            xp[i] = carry.xp[j, i] if resume else 0.0
        for k in range(H):
            u_hist[k] = carry.u_tail[j, k] if resume else 0.0
        for k in range(N):
            u_hist[H + k] = 0.0
        e_prev = carry.e_prev[j] if resume else 0.0
        w_prev = carry.w_prev[j] if resume else 0.0
        es_prev = carry.es_prev[j] if resume else 0.0
        since = carry.since_reset[j] if resume else SINCE_START
        triggered = trig[j]
        hold_j = hold[j]
        n_own = nown[j]
        sum2 = 0.0
        emax = 0.0
        resets = 0
        resets_w = 0
        stable = 1.0
        done = N
        xpeak = 0.0
        for k in range(N):
            # plant output with the inputs held just before kT
            v = u_hist[H + k - 1 - delay] + (dist[s, k - 1] if k >= 1 else w_prev)
            y = Dp * v
            for i in range(npl):
                y += Cp[i] * xp[i]
            ym = y + noise[s, k]
            if q_um > 0.0:
                ym = q_um * np.round(ym / q_um)
            e = ref[s, k] - ym
            # controller: trapezoidal step, then reset on a sign change of e
            # (signals are zero before t = 0: e_{-1} = 0, x_{-1} = 0)
            for i in range(nc):
                acc = Bt[j, i] * (e + e_prev)
                for m in range(nc):
                    acc += Ad[j, i, m] * xc[m]
                xn[i] = acc
            for i in range(nc):
                xc[i] = xn[i]
            es = e
            if triggered:  # the shaped reset's trigger signal e_s = Ct x + Dt e
                es = Dt[j] * e
                for i in range(nc):
                    es += Ct[j, i] * xc[i]
            since += 1
            if ((es * es_prev < 0.0) or (es == 0.0 and es_prev != 0.0)) and since >= hold_j:
                for i in range(nc):
                    if rst[j, i]:
                        xc[i] *= gam[j, i]
                resets += 1
                since = 0
                if k >= k_window:
                    resets_w += 1
                if flags:
                    reset_at[j, k] = 1.0
            es_prev = es
            for i in range(n_own):
                if abs(xc[i]) > xpeak:
                    xpeak = abs(xc[i])
            u = Dc[j] * e
            for i in range(nc):
                u += Cc[j, i] * xc[i]
            if not (np.isfinite(u) and np.isfinite(y)) or abs(y) > limit[s] or abs(u) > 1e12:
                stable = 0.0
                done = k
                break
            u_hist[H + k] = u
            if store:
                e_out[j, k] = e
                y_out[j, k] = y
                u_out[j, k] = u
            if k >= k_window:
                sum2 += e * e
                if abs(e) > emax:
                    emax = abs(e)
            e_prev = e
            # plant state update (ZOH with delay d + eps, disturbance held at the input)
            u0 = u_hist[H + k - delay]
            u1 = u_hist[H + k - delay - 1]
            w = dist[s, k]
            for i in range(npl):
                acc = G0[i] * u0 + G1[i] * u1 + Gw[i] * w
                for m in range(npl):
                    acc += Phi[i, m] * xp[m]
                xq[i] = acc
            for i in range(npl):
                xp[i] = xq[i]
        stats[j, 0] = sum2
        stats[j, 1] = emax
        stats[j, 2] = resets
        stats[j, 3] = done
        stats[j, 4] = stable
        stats[j, 5] = resets_w
        stats[j, 6] = xpeak
        for i in range(nc):
            carry.xc[j, i] = xc[i]
        for i in range(npl):
            carry.xp[j, i] = xp[i]
        for k in range(H):
            carry.u_tail[j, k] = u_hist[done + k]  # u_{done-H} .. u_{done-1}
        carry.e_prev[j] = e_prev
        carry.w_prev[j] = dist[s, done - 1] if done >= 1 else w_prev
        carry.es_prev[j] = es_prev
        carry.since_reset[j] = since


def pad_controllers(dcs: Sequence[DiscreteController]) -> ControllerBank:
    J = len(dcs)
    n = max(1, max(d.Ad.shape[0] for d in dcs))
    nst = np.array([d.Ad.shape[0] for d in dcs], np.int64)
    Ad = np.zeros((J, n, n))
    Bt = np.zeros((J, n))
    Cc = np.zeros((J, n))
    Dc = np.zeros(J)
    gam = np.ones((J, n))
    rst = np.zeros((J, n), np.bool_)
    Ct = np.zeros((J, n))
    Dt = np.ones(J)
    trig = np.zeros(J, np.bool_)
    hold = np.array([d.hold_samples for d in dcs], np.int64)
    nown = np.array([d.n_own for d in dcs], np.int64)
    for j, d in enumerate(dcs):
        k = d.Ad.shape[0]
        Ad[j, :k, :k], Bt[j, :k], Cc[j, :k], Dc[j] = d.Ad, d.Bt, d.C, d.D
        gam[j, :k], rst[j, :k] = d.gamma, d.is_reset
        if d.Ct is not None:
            Ct[j, :k], Dt[j], trig[j] = d.Ct, d.Dt, True
    return ControllerBank(nst, Ad, Bt, Cc, Dc, gam, rst, nown, Ct, Dt, trig, hold)


def run_kernel(
    dcs: Sequence[DiscreteController],
    dp: DiscretePlant,
    scn: np.ndarray,
    ref: np.ndarray,
    dist: np.ndarray,
    noise: np.ndarray,
    q_um: float,
    limit: np.ndarray,
    k_window: int,
    store: bool,
    threads: int = 1,
):
    """Run the compiled kernel for jobs (controller dcs[j], scenario scn[j]); optionally on several threads."""
    return run_bank(
        pad_controllers(dcs), dp, Signals(scn, ref, dist, noise, limit), q_um, k_window, store, threads=threads
    )[:4]


def run_bank(
    bank: ControllerBank,
    dp: DiscretePlant,
    signals: Signals,
    q_um: float,
    k_window: int,
    store: bool,
    carry: LoopState | None = None,
    threads: int = 1,
    reset_at: np.ndarray | None = None,
):
    """:func:`run_kernel` on a padded bank; with ``carry`` the jobs go on from that state (updated in place);
    ``reset_at`` (J, N) zeros: set to 1 where a job reset.

    Returns (e, y, u, stats, carry)."""
    J, N = bank.Ad.shape[0], signals.ref.shape[1]
    shape = (J, N) if store else (J, 0)
    e_out, y_out, u_out = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    stats = np.zeros((J, 7))
    resume = carry is not None
    state = carry if carry is not None else LoopState.zeros(J, bank.Ad.shape[1], dp)
    scn = signals.scenario
    H = dp.delay_samples + 1

    def part(sl):
        flags = reset_at[sl] if reset_at is not None else np.zeros((sl.stop - sl.start, 0))
        outputs = Outputs(e_out[sl], y_out[sl], u_out[sl], stats[sl], np.zeros(H + N), flags)
        _run_batch(
            bank.rows(sl),
            dp,
            signals._replace(scenario=scn[sl]),
            outputs,
            float(q_um),
            int(k_window),
            store,
            state.rows(sl),
            resume,
        )

    if threads > 1 and J > 1:
        chunks = np.array_split(np.arange(J), min(threads, J))
        with ThreadPoolExecutor(len(chunks)) as ex:
            list(ex.map(part, [slice(c[0], c[-1] + 1) for c in chunks]))
    else:
        part(slice(0, J))
    return e_out, y_out, u_out, stats, state
