"""The RK4 step over blocks of samples, in the structure-of-arrays form LLVM vectorises (Numba's default kernel).

:func:`rk4_blocks` does what :func:`mmg.simulation.numba_kernels.rk4_batch` does, :data:`BLOCK` samples at a time: each
block's state, rudder ramps, steps and stage rudder angles are rows of flat arrays, its constants rows of
:func:`block_constants` (gathered per sample for a subset of the batch, an event's partial steps),
and each RK4 stage is one loop over the block (a compiled function with fixed row offsets, so that LLVM can
see that its iterations are independent). The model is not restated: :data:`mmg.model.dynamics.MODEL_FUNCTIONS` run
as written, and so do the rudder's (:data:`mmg.model.rudder.RUDDER_FUNCTIONS`): copies of their code with ``np`` rebound
(as the torch backend does) to a namespace whose sin, cos, exp and arctan2 are the branch-free functions below (pip's
llvmlite has no vector math library), and ``c["R0"]`` a field of a named tuple of the sample's coefficients. Those
functions are within 2 ulp of the C library's (tests/mmg/test_backends.py), so trajectories agree with the one-sample
kernel to rounding (within 2.3e-13 of each variable's scale over zig-zags with a 5 % coefficient spread), not bit for
bit; a sample's result never depends on the other samples of its block, nor on where its arrays lie (:data:`FLAGS`).
"""

from __future__ import annotations

import builtins
import math
import operator
import types
from collections import namedtuple
from fractions import Fraction

import numba
import numpy as np
from llvmlite import ir
from numba import types as nbtypes
from numba.extending import intrinsic, overload

from mmg.model import forces
from mmg.model.dynamics import KERNEL_COLUMNS, MODEL_FUNCTIONS, BodyTerms, kernel_columns
from mmg.model.engine import ENGINE_FUNCTIONS
from mmg.model.rudder import RUDDER_FUNCTIONS
from mmg.simulation.numba_kernels import CACHE_DIR, caching_in

BLOCK = 64  # samples per block: 4 and 8 are not vectorised; 16, 32, 64 gave 220, 200, 180 ns per sample-step

# --- constants, from their definitions -------------------------------------------------------------
_PI = Fraction("3.14159265358979323846264338327950288419716939937510582097494459230781640628620899863")
_LN2 = Fraction("0.693147180559945309417232121458176568075500134360255254120680009493393621969694715605")


def _parts(x: Fraction, n: int, bits: int) -> tuple:
    """x as n floats, all but the last exactly ``bits`` significant bits (so k * part is exact for small k)."""
    out = []
    for _ in range(n - 1):
        scale = Fraction(2) ** (bits - math.frexp(float(x))[1])
        hi = Fraction(math.floor(x * scale)) / scale
        out.append(float(hi))
        x -= hi
    return (*out, float(x))


_PIO2_1, _PIO2_2, _PIO2_3 = _parts(_PI / 2, 3, 33)
_LN2_1, _LN2_2 = _parts(_LN2, 2, 42)
_PI_HI, _PI_LO = _parts(_PI, 2, 53)
_PIO2_HI, _PIO2_LO = _parts(_PI / 2, 2, 53)
_PIO4_HI, _PIO4_LO = _parts(_PI / 4, 2, 53)
_TWO_OVER_PI, _INV_LN2 = float(2 / _PI), float(1 / _LN2)
_TAN_PI_8 = math.sqrt(2.0) - 1.0
_ROUND = 1.5 * 2.0**52  # (x + _ROUND) - _ROUND rounds x to the nearest integer for |x| < 2^51
# Taylor coefficients: sin (x^3 .. x^17), cos (x^4 .. x^18) on |x| <= pi/4, exp (x^2 .. x^13) on
# |x| <= ln2/2, atan (x^3 .. x^41) on |x| <= tan(pi/8); each truncation is below 1e-17 relative.
_S = tuple(float(Fraction((-1) ** n, math.factorial(2 * n + 1))) for n in range(1, 9))
_C = tuple(float(Fraction((-1) ** n, math.factorial(2 * n))) for n in range(2, 10))
_E = tuple(float(Fraction(1, math.factorial(n))) for n in range(2, 14))
_A = tuple(float(Fraction((-1) ** n, 2 * n + 1)) for n in range(1, 21))

# Every function here is compiled with these flags (the inlined ones with their caller's). Numpy's error model only:
# no fast-math flag, not even ``contract`` (FMA), which made the kernel 18-20 % faster but its bits depend on memory
# addresses: LLVM guards a vectorised loop with run-time overlap checks of its arrays and falls back to a scalar loop,
# and the two fused differently (3 of 90 repeats of one 775-sample zig-zag on 1-3 threads differed by an ulp;
# without it, 0 of 150).
FLAGS = {"error_model": "numpy"}
inline = numba.njit(inline="always", **FLAGS)  # the model's functions: inlined into the block loop by Numba
# The math below is left to LLVM's inliner (it inlines every one of them into the loop, which it still vectorises,
# to the same bits): Numba's own inlining copies a callee's IR at every call site, which made compiling the
# kernel 2.5 times slower (the model calls sin, cos, sqrt, exp, atan2 and the Horner steps dozens of times).
small = numba.njit(**FLAGS)


@small
def _horner4(z, a, i, tail):
    """a[i] + a[i+1] z + a[i+2] z^2 + a[i+3] z^3 + tail z^4 (Horner's scheme, written out for the vectoriser)."""
    return a[i] + z * (a[i + 1] + z * (a[i + 2] + z * (a[i + 3] + z * tail)))


@intrinsic
def _as_float(typingctx, bits):
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return nbtypes.float64(nbtypes.int64), codegen


@intrinsic
def _wide_vectors(typingctx):
    """Lets LLVM use the widest vectors (AVX-512) in the calling function: the attribute clang's
    ``-mprefer-vector-width=512`` sets, which llvmlite's attribute list does not know by name."""
    def codegen(context, builder, signature, args):
        try:  # a hint only: the lanes compute the same bits at any width
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        except Exception:
            pass
        return context.get_dummy_value()

    return nbtypes.none(), codegen


@small
def _sincos(x):
    """(sin x, cos x): x = k pi/2 + r (Cody-Waite, pi/2 in three parts; good for |x| < 1e6), then the quadrant."""
    k = (x * _TWO_OVER_PI + _ROUND) - _ROUND
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    s = r + r * z * _horner4(z, _S, 0, _horner4(z, _S, 4, 0.0))
    half = 0.5 * z
    w = 1.0 - half
    c = w + (((1.0 - w) - half) + z * z * _horner4(z, _C, 0, _horner4(z, _C, 4, 0.0)))
    q = np.int64(k)
    swap = (q & 1) != 0
    sin_x = c if swap else s
    cos_x = s if swap else c
    sin_x = -sin_x if (q & 2) != 0 else sin_x
    cos_x = -cos_x if ((q + 1) & 2) != 0 else cos_x
    return sin_x, cos_x


@small
def sin(x):
    return _sincos(x)[0]


@small
def cos(x):
    return _sincos(x)[1]


@small
def exp(x):
    """e^x = 2^k e^r, |r| <= ln2/2; 0 below x = -708 (where e^x < 3.4e-308)."""
    xc = min(max(x, -708.0), 710.0) if x == x else x
    k = (xc * _INV_LN2 + _ROUND) - _ROUND
    r = (xc - k * _LN2_1) - k * _LN2_2
    e_r = 1.0 + (r + r * r * _horner4(r, _E, 0, _horner4(r, _E, 4, _horner4(r, _E, 8, 0.0))))
    e_x = e_r * _as_float((np.int64(k) + 1022) << 52) * 2.0  # 2^(k-1) * 2: e^710 overflows to inf
    return 0.0 if x < -708.0 else e_x


@small
def arctan2(y, x):
    """atan2 in every quadrant from atan(t), t = min/max of |x|, |y| in [0, 1], reduced to |t| <= tan(pi/8)."""
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    small = ax if swap else ay
    big = ay if swap else ax
    t = small / big if big != 0.0 else small  # 0 at the origin; NaN stays NaN
    reduced = t > _TAN_PI_8
    z = (t - 1.0) / (t + 1.0) if reduced else t
    z2 = z * z
    tail = _horner4(z2, _A, 8, _horner4(z2, _A, 12, _horner4(z2, _A, 16, 0.0)))
    a = z + z * z2 * _horner4(z2, _A, 0, _horner4(z2, _A, 4, tail))
    a = _PIO4_HI + (a + _PIO4_LO) if reduced else a
    a = _PIO2_HI + (_PIO2_LO - a) if swap else a
    a = _PI_HI + (_PI_LO - a) if math.copysign(1.0, x) < 0.0 else a
    return math.copysign(a, y)


@small
def interp(x, xp, fp):
    """np.interp on a uniform grid ``xp`` (the four-quadrant tables'), x clipped to it: one gather per side."""
    n = xp.shape[0]
    step = xp[1] - xp[0]
    position = min(max((x - xp[0]) / step, 0.0), n - 1.0)
    k = min(np.int64(position), n - 2)
    w = position - k
    return fp[k] + w * (fp[k + 1] - fp[k])


_block_np = types.ModuleType("mmg.simulation.numba_block.np")
_block_np.sin, _block_np.cos, _block_np.exp, _block_np.arctan2 = sin, cos, exp, arctan2
_block_np.sqrt, _block_np.abs, _block_np.pi = small(lambda x: math.sqrt(x)), small(lambda x: abs(x)), np.pi
_block_np.maximum, _block_np.minimum = small(lambda a, b: max(a, b)), small(lambda a, b: min(a, b))
_block_np.interp = interp

_scope = {"__builtins__": builtins, "__name__": __name__, "np": _block_np}
for _fn in MODEL_FUNCTIONS + RUDDER_FUNCTIONS + ENGINE_FUNCTIONS:
    _scope[_fn.__name__] = inline(types.FunctionType(_fn.__code__, _scope, _fn.__name__, _fn.__defaults__))
_scope["select"] = forces.select  # a branch (mmg.simulation.numba_kernels)
_totals, _derivatives, _stage_angles = _scope["flagged_force_totals"], _scope["state_derivatives"], _scope["stage_angles"]
_stage_revolutions, _environment = _scope["stage_revolutions"], _scope["environment_derivatives"]

# --- a block: rows of BLOCK values in flat arrays (fixed offsets, so LLVM sees the loops' dependences) ---------
_NCOEF = len(KERNEL_COLUMNS)
_BODY = _NCOEF  # rows of a block's constants: coefficients, then BodyTerms
_CONSTANT_ROWS = _BODY + len(BodyTerms._fields)
# rows of a block's per-step inputs: what the step is given, then what _rudder makes of it
_T, _H, _COMMAND, _START_TIME, _START_ANGLE, _NP = range(6)
_H1, _H2, _SPLIT, _ANGLES = 6, 7, 8, 9  # _ANGLES: 5 rows, the rudder at the stage times
_REVS = 14  # 5 rows: the propeller revolutions at the stage times
_STEP_ROWS = 19
EXTENDED = False  # the force model of the block loop: a constant of each variant's scope (_variant)

_Coefficients = namedtuple("_Coefficients", KERNEL_COLUMNS)  # c of the model: c["R0"] is the field R0


def _coefficients_at(constants, i):
    """The :class:`_Coefficients` of the block's sample i."""


@overload(_coefficients_at, inline="always")
def _coefficients_at_impl(constants, i):
    loads = ", ".join(f"constants[{k * BLOCK} + i]" for k in range(_NCOEF))
    scope = {"_Coefficients": _Coefficients}
    exec(f"def impl(constants, i):\n    return _Coefficients({loads})", scope)
    return scope["impl"]


@overload(operator.getitem)
def _coefficient_getitem(row, key):
    if isinstance(row, nbtypes.BaseNamedTuple) and row.instance_class is _Coefficients \
            and isinstance(key, nbtypes.StringLiteral):
        k = KERNEL_COLUMNS.index(key.literal_value)
        return lambda row, key: row[k]


@numba.njit(**FLAGS)
def _rudder(inputs, rate, astern, order, duration):
    """Each sample's steps, its rudder angle and its propeller revolutions at their stage times
    (:func:`mmg.model.rudder.stage_angles`, :func:`mmg.model.engine.stage_revolutions`); whether any sample of the
    block has its step split at a ramp corner."""
    B = BLOCK
    _wide_vectors()
    for i in range(B):
        h1, h2, split, a0, a1, a2, a3, a4 = _stage_angles(
            inputs[_T * B + i], inputs[_H * B + i], inputs[_COMMAND * B + i], inputs[_START_TIME * B + i],
            inputs[_START_ANGLE * B + i], rate)
        inputs[_H1 * B + i], inputs[_H2 * B + i], inputs[_SPLIT * B + i] = h1, h2, 1.0 if split else 0.0
        inputs[_ANGLES * B + i], inputs[(_ANGLES + 1) * B + i], inputs[(_ANGLES + 2) * B + i] = a0, a1, a2
        inputs[(_ANGLES + 3) * B + i], inputs[(_ANGLES + 4) * B + i] = a3, a4
        n0, n1, n2, n3, n4 = _stage_revolutions(inputs[_T * B + i], h1, h2, inputs[_NP * B + i], astern, order, duration)
        inputs[_REVS * B + i], inputs[(_REVS + 1) * B + i], inputs[(_REVS + 2) * B + i] = n0, n1, n2
        inputs[(_REVS + 3) * B + i], inputs[(_REVS + 4) * B + i] = n3, n4
    any_split = 0.0
    for i in range(B):
        any_split = max(any_split, inputs[_SPLIT * B + i])
    return any_split > 0.0


def _stage(y, k_in, k_out, constants, inputs, angle, h, scale, first, p, w, standard):
    """k_out = f(y + scale h k_in) over the block; f(y) itself where ``first`` (the scalar step's first stage); the
    rudder angle in row ``angle`` of ``inputs``, the revolutions in the same row of the _REVS rows. The force model
    is the variant's (``EXTENDED``, a constant of its scope, so that the standard model's loop holds nothing else);
    ``standard[i]`` drops to 0 where the lane's state leaves the MMG standard's regime
    (:func:`mmg.model.forces.force_terms`). In the environment (``w.active``) f is
    :func:`mmg.model.dynamics.environment_derivatives`'s."""
    B = BLOCK
    active = w.active > 0.0
    _wide_vectors()
    for i in range(B):
        hh = scale * inputs[h * B + i]
        u = y[i] if first else y[i] + hh * k_in[i]
        v = y[B + i] if first else y[B + i] + hh * k_in[B + i]
        r = y[2 * B + i] if first else y[2 * B + i] + hh * k_in[2 * B + i]
        psi = y[5 * B + i] if first else y[5 * B + i] + hh * k_in[5 * B + i]
        body = BodyTerms(constants[_BODY * B + i], constants[(_BODY + 1) * B + i], constants[(_BODY + 2) * B + i],
                         constants[(_BODY + 3) * B + i], constants[(_BODY + 4) * B + i])
        c = _coefficients_at(constants, i)
        X, Y, N, inside = _totals(u, v, r, inputs[angle * B + i], inputs[(angle - _ANGLES + _REVS) * B + i], p, c,
                                  EXTENDED)
        standard[i] = standard[i] if inside else 0.0
        if active:
            k = _environment(u, v, r, psi, X, Y, N, body, w, c)
        else:
            k = _derivatives(u, v, r, psi, X, Y, N, body)
        k_out[i], k_out[B + i], k_out[2 * B + i], k_out[3 * B + i], k_out[4 * B + i], k_out[5 * B + i] = k


def _step(y, z, k1, k2, k3, k4, constants, inputs, angle, h, p, w, standard):
    """One RK4 step of the block y into z: :func:`mmg.simulation.numba_kernels.rk4_sample_step`'s stages and sums."""
    B = BLOCK
    _stage(y, k1, k1, constants, inputs, angle, h, 0.0, True, p, w, standard)
    _stage(y, k1, k2, constants, inputs, angle + 1, h, 0.5, False, p, w, standard)
    _stage(y, k2, k3, constants, inputs, angle + 1, h, 0.5, False, p, w, standard)
    _stage(y, k3, k4, constants, inputs, angle + 2, h, 1.0, False, p, w, standard)
    for q in range(6):
        for i in range(B):
            j = q * B + i
            z[j] = y[j] + inputs[h * B + i] / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])


def _blocks(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, constants, out, outside):
    """:func:`mmg.simulation.numba_kernels.rk4_batch` block by block; ``constants`` from :func:`block_constants`. With
    ``rows`` (empty: all), sample i is the batch's ``rows[i]``: its constants are gathered into a block."""
    astern, order, duration = engine
    standard = np.ones(BLOCK)
    B = BLOCK
    n = state.shape[1]
    subset = rows.shape[0] > 0
    y, z1, z2 = np.zeros(6 * B), np.zeros(6 * B), np.zeros(6 * B)
    k1, k2, k3, k4 = np.zeros(6 * B), np.zeros(6 * B), np.zeros(6 * B), np.zeros(6 * B)
    inputs = np.zeros(_STEP_ROWS * B)
    gathered = np.zeros(constants.shape[1])
    for b in range(-(-n // B)):
        b0 = b * B
        m = min(B, n - b0)
        for i in range(B):
            j = b0 + min(i, m - 1)  # a short last block repeats its last sample
            g = rows[j] if subset else j
            for q in range(6):
                y[q * B + i] = state[q, j]
            inputs[_T * B + i], inputs[_H * B + i], inputs[_NP * B + i] = t[j], h[j], n_P[g]
            inputs[_COMMAND * B + i], inputs[_START_TIME * B + i] = command[j], start_time[j]
            inputs[_START_ANGLE * B + i] = start_angle[j]
            if subset:
                for row in range(_CONSTANT_ROWS):
                    gathered[row * B + i] = constants[g // B, row * B + g % B]
        c = gathered if subset else constants[b]
        split = _rudder(inputs, rate, astern, order, duration)
        standard[:] = 1.0
        _step(y, z1, k1, k2, k3, k4, c, inputs, _ANGLES, _H1, p, w, standard)
        if split:
            _step(z1, z2, k1, k2, k3, k4, c, inputs, _ANGLES + 2, _H2, p, w, standard)
        for i in range(m):
            outside[b0 + i] = standard[i] == 0.0
            z = z2 if inputs[_SPLIT * B + i] != 0.0 else z1
            for q in range(6):
                out[q, b0 + i] = z[q * B + i]


def _yaw_rates(saved, rows, p, w, constants, out, outside):
    """dr/dt of every saved state into ``out`` ``(time, sample)``: the first stage of :func:`_step` (f of the state
    itself) over blocks of samples, one saved time at a time. ``saved`` ``(6, time, sample)``: u, v, r, psi, the rudder
    angle and the revolutions saved with them, all finite. ``rows`` (empty: all): sample i is the batch's ``rows[i]``
    (its constants gathered into the block). ``outside[q, i]`` is set where the state lies outside the standard's
    regime (its rate is then the extended model's to take)."""
    B = BLOCK
    n_t, n = saved.shape[1], saved.shape[2]
    subset = rows.shape[0] > 0
    standard = np.ones(B)
    y, k = np.zeros(6 * B), np.zeros(6 * B)
    inputs = np.zeros(_STEP_ROWS * B)
    gathered = np.zeros(constants.shape[1])
    for b in range(-(-n // B)):
        b0 = b * B
        m = min(B, n - b0)
        if subset:
            for i in range(B):
                g = rows[b0 + min(i, m - 1)]
                for row in range(_CONSTANT_ROWS):
                    gathered[row * B + i] = constants[g // B, row * B + g % B]
        c = gathered if subset else constants[b]
        for q in range(n_t):
            for i in range(B):
                j = b0 + min(i, m - 1)  # a short last block repeats its last sample
                y[i], y[B + i], y[2 * B + i], y[5 * B + i] = saved[0, q, j], saved[1, q, j], saved[2, q, j], saved[3, q, j]
                inputs[_ANGLES * B + i], inputs[_REVS * B + i] = saved[4, q, j], saved[5, q, j]
                standard[i] = 1.0
            _stage(y, k, k, c, inputs, _ANGLES, _H, 0.0, True, p, w, standard)
            for i in range(m):
                out[q, b0 + i] = k[2 * B + i]
                outside[q, b0 + i] = standard[i] == 0.0


def _variant(extended: bool):
    """The block loop compiled with the standard's model (``extended`` False) or the extended one: :func:`_stage`,
    :func:`_step`, :func:`_blocks` and :func:`_yaw_rates` copied into a scope of their own, where ``EXTENDED`` is a
    constant."""
    scope = {**globals(), "EXTENDED": extended}
    variant = "extended" if extended else "standard"
    for fn, jit in ((_stage, numba.njit(**FLAGS)), (_step, numba.njit(**FLAGS)), (_blocks, numba.njit(nogil=True, **FLAGS)),
                    (_yaw_rates, numba.njit(nogil=True, **FLAGS))):
        copy = types.FunctionType(fn.__code__, scope, fn.__name__, fn.__defaults__)
        # a name of the variant's own: Numba names a compiled function by its qualified name and a number counted in
        # the process that compiles it, so the two variants' copies, compiled in two processes
        # (mmg.simulation.numba_backend.prepare_kernel_in_background) and cached, could carry one name, and the
        # kernel that loads second would call the other variant's code
        copy.__qualname__ = f"{fn.__qualname__}_{variant}"
        scope[fn.__name__] = jit(copy)
    return scope["_blocks"], scope["_yaw_rates"]


(_standard_blocks, _standard_rates), (_extended_blocks, _extended_rates) = _variant(False), _variant(True)


with caching_in(CACHE_DIR):

    @numba.njit(cache=CACHE_DIR is not None, nogil=True, **FLAGS)
    def rk4_blocks(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, constants, out,
                   outside):
        """:func:`_blocks` with the MMG standard's model (``outside``: the samples to step again with the extended)."""
        _standard_blocks(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, constants, out,
                         outside)

    @numba.njit(cache=CACHE_DIR is not None, nogil=True, **FLAGS)
    def rk4_blocks_extended(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, constants,
                            out, outside):
        """:func:`_blocks` with the extended model (the low-speed hull, the four-quadrant propeller)."""
        _extended_blocks(state, t, h, command, start_time, start_angle, rate, rows, n_P, engine, p, w, constants, out,
                         outside)

    @numba.njit(cache=CACHE_DIR is not None, nogil=True, **FLAGS)
    def yaw_rate_blocks(saved, rows, p, w, constants, out, outside):
        """:func:`_yaw_rates` with the MMG standard's model (``outside``: the states to evaluate with the extended)."""
        _standard_rates(saved, rows, p, w, constants, out, outside)

    @numba.njit(cache=CACHE_DIR is not None, nogil=True, **FLAGS)
    def yaw_rate_blocks_extended(saved, rows, p, w, constants, out, outside):
        """:func:`_yaw_rates` with the extended model (the low-speed hull, the four-quadrant propeller)."""
        _extended_rates(saved, rows, p, w, constants, out, outside)


def block_constants(columns: dict, body: np.ndarray, n: int) -> np.ndarray:
    """``(block, row * BLOCK + sample)``: each block's coefficients and environment terms (KERNEL_COLUMNS order) and
    ``body`` (:func:`mmg.simulation.numba_kernels.body_terms`) rows; a short last block repeats its last sample
    (KeyError names a missing coefficient)."""
    rows = kernel_columns(columns, n) + list(body)
    blocks, full = -(-n // BLOCK), n // BLOCK
    out = np.empty((blocks, _CONSTANT_ROWS, BLOCK))
    for r, values in enumerate(rows):  # each row written into place: no stacked, gathered and transposed copies
        out[:full, r] = values[:full * BLOCK].reshape(full, BLOCK)
        if full < blocks:
            out[full, r, :n - full * BLOCK] = values[full * BLOCK:]
            out[full, r, n - full * BLOCK:] = values[n - 1]
    return out.reshape(blocks, -1)
