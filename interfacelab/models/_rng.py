"""Numba random-number kernels: xoshiro256**, SplitMix64 seeding, ziggurat samplers.

Everything here is a plain ``@njit`` function on scalars and small arrays, so that
kernels running under ``prange`` can hold one independent stream per sample:

* :func:`_next_u64` -- one step of xoshiro256** (Blackman & Vigna 2021) on a
  ``uint64[4]`` state array, updated in place.
* :func:`_seed_stream` -- fills a state from ``(seed, index)``: a SplitMix64 hash of
  the pair gives a 64-bit key (injective in ``index`` for a fixed seed), and four
  SplitMix64 outputs from that key give the xoshiro state, as the xoshiro authors
  recommend.  Stream ``index`` therefore depends on nothing but ``seed`` and
  ``index``: not on thread count, not on how the samples are split into calls.
* :func:`_u64_to_unit_co` / :func:`_u64_to_unit_oc` -- the top 53 bits as a double
  in [0, 1) or (0, 1]; :func:`_uniform_co`, :func:`_uniform_oc` draw one.
* :func:`_normal`, :func:`_exponential`, :func:`_laplace` -- 256-layer ziggurat
  samplers (Marsaglia & Tsang 2000) for the standard normal, the standard
  exponential and the standard Laplace (sign times exponential).  The normal tail
  uses Marsaglia's (1964) exponential rejection, the exponential tail its
  memorylessness.

The tables (``ZIG_NORMAL`` and ``ZIG_EXP``: each a tuple ``(k, w, f)`` of 256-entry
arrays, ``k`` uint64 and ``w``, ``f`` float64) are computed once at import from the
right edge ``r`` of the base layer; they are passed to the kernels as arguments.

The scalar kernels are compiled with ``inline="always"``: a call that numba does not
inline passes the state array by reference counting, which costs ~40 ns per draw.

Bit usage of one 64-bit draw in the ziggurat: bits 0-7 the layer, bit 8 the sign,
bits 11-63 (53 bits) the abscissa.  Numba promotes mixed uint64/int64 arithmetic to
float64, so every shift, mask and multiplier below is an explicit ``np.uint64``.

References
----------
D. Blackman and S. Vigna, "Scrambled linear pseudorandom number generators",
ACM Trans. Math. Softw. 47, 36 (2021), https://doi.org/10.1145/3460772.
G. Marsaglia and W. W. Tsang, "The ziggurat method for generating random
variables", J. Stat. Softw. 5(8) (2000), https://doi.org/10.18637/jss.v005.i08.
G. Marsaglia, "Generating a variable from the tail of the normal distribution",
Technometrics 6, 101 (1964), https://doi.org/10.1080/00401706.1964.10490150.
"""

import math

import numpy as np
from numba import njit

_ONE = np.uint64(1)
_S7 = np.uint64(7)
_S8 = np.uint64(8)
_S11 = np.uint64(11)
_S17 = np.uint64(17)
_S27 = np.uint64(27)
_S30 = np.uint64(30)
_S31 = np.uint64(31)
_S45 = np.uint64(45)
_M5 = np.uint64(5)
_M9 = np.uint64(9)
_LAYER_MASK = np.uint64(0xFF)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_INDEX_MULT = np.uint64(0xD1B54A32D192ED03)  # odd, so i -> i * _INDEX_MULT is a bijection
_TWO_M53 = 2.0**-53

#: Right edge of the 256-layer ziggurat base strip (Marsaglia & Tsang 2000).
ZIG_NORMAL_R = 3.6541528853610088
ZIG_EXP_R = 7.69711747013104972


# --------------------------------------------------------------------------- tables


def _ziggurat_tables(r: float, f, f_inverse, tail_area: float):
    """Return ``(k, w, f_layer)`` for a 256-layer ziggurat of the decreasing density ``f``.

    ``f`` is the unnormalised density (f(0) = 1), ``f_inverse`` its inverse on
    [0, inf) and ``tail_area`` the integral of f over [r, inf).  Layer 0 is the base
    strip (rectangle r x f(r) plus the tail), layers 255 ... 1 are stacked above it
    with the right edges x_255 = r > ... > x_1; each has the area
    v = r f(r) + tail_area.  With 53-bit integers j, layer i draws x = j * w[i] and
    accepts at once when j < k[i].
    """
    m = 2.0**53
    n = 256
    v = r * f(r) + tail_area
    k = np.zeros(n, dtype=np.uint64)
    w = np.zeros(n)
    fl = np.zeros(n)
    q = v / f(r)
    k[0] = np.uint64(int((r / q) * m))
    k[1] = np.uint64(0)
    w[0] = q / m
    w[n - 1] = r / m
    fl[0] = 1.0
    fl[n - 1] = f(r)
    x_prev = r
    for i in range(n - 2, 0, -1):
        # layer i+1 has area x_{i+1} (f(x_i) - f(x_{i+1})) = v: solve for the next edge x_i
        x = f_inverse(v / x_prev + f(x_prev))
        k[i + 1] = np.uint64(int((x / x_prev) * m))
        x_prev = x
        fl[i] = f(x)
        w[i] = x / m
    return k, w, fl


def _f_normal(x: float) -> float:
    return math.exp(-0.5 * x * x)


def _f_normal_inverse(y: float) -> float:
    return math.sqrt(-2.0 * math.log(y))


def _f_exp(x: float) -> float:
    return math.exp(-x)


def _f_exp_inverse(y: float) -> float:
    return -math.log(y)


def _build_tables():
    tail_normal = math.sqrt(math.pi / 2.0) * math.erfc(ZIG_NORMAL_R / math.sqrt(2.0))
    normal = _ziggurat_tables(ZIG_NORMAL_R, _f_normal, _f_normal_inverse, tail_normal)
    expo = _ziggurat_tables(ZIG_EXP_R, _f_exp, _f_exp_inverse, math.exp(-ZIG_EXP_R))
    for arr in (*normal, *expo):
        arr.setflags(write=False)
    return normal, expo


#: Ziggurat tables ``(k, w, f)`` for the standard normal and the standard exponential.
ZIG_NORMAL, ZIG_EXP = _build_tables()


# --------------------------------------------------------------------------- generators


@njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << k) | (x >> (np.uint64(64) - k))


@njit(cache=True, inline="always")
def _splitmix64_mix(z):
    """The SplitMix64 output function (a bijection of uint64)."""
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def _splitmix64_next(x):
    """One SplitMix64 step: return ``(new_state, output)``."""
    x = np.uint64(x) + _GOLDEN
    return x, _splitmix64_mix(x)


@njit(cache=True, inline="always")
def _seed_stream(seed, index, state):
    """Fill ``state`` (uint64[4]) with the xoshiro256** state of stream ``(seed, index)``."""
    key = _splitmix64_mix(
        _splitmix64_mix(np.uint64(seed) + _GOLDEN) ^ (np.uint64(index) * _INDEX_MULT)
    )
    for j in range(4):
        key, out = _splitmix64_next(key)
        state[j] = out


@njit(cache=True, inline="always")
def _next_u64(state):
    """One xoshiro256** output; advances ``state`` in place."""
    s0 = state[0]
    s1 = state[1]
    s2 = state[2]
    s3 = state[3]
    result = _rotl(s1 * _M5, _S7) * _M9
    t = s1 << _S17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _S45)
    state[0] = s0
    state[1] = s1
    state[2] = s2
    state[3] = s3
    return result


@njit(cache=True, inline="always")
def _u64_to_unit_co(x):
    """Top 53 bits of ``x`` as a double in [0, 1)."""
    return np.float64(x >> _S11) * _TWO_M53


@njit(cache=True, inline="always")
def _u64_to_unit_oc(x):
    """Top 53 bits of ``x`` as a double in (0, 1]."""
    return (np.float64(x >> _S11) + 1.0) * _TWO_M53


@njit(cache=True, inline="always")
def _uniform_co(state):
    """Uniform double in [0, 1)."""
    return _u64_to_unit_co(_next_u64(state))


@njit(cache=True, inline="always")
def _uniform_oc(state):
    """Uniform double in (0, 1] (safe for ``log``)."""
    return _u64_to_unit_oc(_next_u64(state))


@njit(cache=True, inline="always")
def _sign_of_bit8(u):
    """+1.0 or -1.0 from bit 8 of ``u`` (branch-free: a random sign mispredicts half the time)."""
    return 1.0 - 2.0 * np.float64((u >> _S8) & _ONE)


@njit(cache=True, inline="always")
def _normal(state, kn, wn, fn):
    """Standard normal deviate by the 256-layer ziggurat.

    The tail beyond r is Marsaglia's (1964) rejection method.  It runs inside the one
    loop (``in_tail``) rather than a nested one: with a nested loop numba keeps
    reference-count operations on the array arguments in the hot path (~40 ns/draw).
    """
    in_tail = False
    sign = 1.0
    while True:
        if in_tail:
            xt = -math.log(_uniform_oc(state)) / ZIG_NORMAL_R
            yt = -math.log(_uniform_oc(state))
            if yt + yt > xt * xt:
                return sign * (ZIG_NORMAL_R + xt)
            continue
        u = _next_u64(state)
        i = np.intp(u & _LAYER_MASK)
        j = u >> _S11
        sign = _sign_of_bit8(u)
        x = np.float64(j) * wn[i]
        if j < kn[i]:
            return sign * x
        if i == 0:
            in_tail = True
        elif fn[i] + _uniform_co(state) * (fn[i - 1] - fn[i]) < math.exp(-0.5 * x * x):
            return sign * x


@njit(cache=True, inline="always")
def _exponential_and_sign(state, ke, we, fe):
    """Standard exponential E by the 256-layer ziggurat, and an independent sign (+-1.0).

    The tail beyond r is r + E' by memorylessness.
    """
    while True:
        u = _next_u64(state)
        i = np.intp(u & _LAYER_MASK)
        j = u >> _S11
        x = np.float64(j) * we[i]
        if j < ke[i]:
            return x, _sign_of_bit8(u)
        if i == 0:
            return ZIG_EXP_R - math.log(_uniform_oc(state)), _sign_of_bit8(u)
        if fe[i] + _uniform_co(state) * (fe[i - 1] - fe[i]) < math.exp(-x):
            return x, _sign_of_bit8(u)


@njit(cache=True, inline="always")
def _exponential(state, ke, we, fe):
    """Standard exponential deviate by the 256-layer ziggurat."""
    x, _ = _exponential_and_sign(state, ke, we, fe)
    return x


@njit(cache=True, inline="always")
def _laplace(state, ke, we, fe):
    """Standard Laplace deviate (density exp(-|x|)/2): a ziggurat exponential with a sign."""
    x, sign = _exponential_and_sign(state, ke, we, fe)
    return sign * x


# --------------------------------------------------------------------------- array fillers
# (used by tests and benchmarks; simulation kernels call the scalar samplers directly)


@njit(cache=True)
def _fill_u64(seed, index, out):
    state = np.empty(4, dtype=np.uint64)
    _seed_stream(seed, index, state)
    for n in range(out.size):
        out[n] = _next_u64(state)


@njit(cache=True)
def _fill_normal(seed, index, out, kn, wn, fn):
    state = np.empty(4, dtype=np.uint64)
    _seed_stream(seed, index, state)
    for n in range(out.size):
        out[n] = _normal(state, kn, wn, fn)


@njit(cache=True)
def _fill_exponential(seed, index, out, ke, we, fe):
    state = np.empty(4, dtype=np.uint64)
    _seed_stream(seed, index, state)
    for n in range(out.size):
        out[n] = _exponential(state, ke, we, fe)


@njit(cache=True)
def _fill_laplace(seed, index, out, ke, we, fe):
    state = np.empty(4, dtype=np.uint64)
    _seed_stream(seed, index, state)
    for n in range(out.size):
        out[n] = _laplace(state, ke, we, fe)


@njit(cache=True)
def _fill_uniform(seed, index, out, open_low):
    state = np.empty(4, dtype=np.uint64)
    _seed_stream(seed, index, state)
    for n in range(out.size):
        out[n] = _uniform_oc(state) if open_low else _uniform_co(state)
