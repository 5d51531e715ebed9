"""Slow, readable pure-Python references for the bridge and RNG kernels.

Each function mirrors one kernel of ``interfacelab.models._rng`` or
``interfacelab.models._bridge_kernels`` operation for operation, with Python
integers masked to 64 bits, so the tests can demand bit-for-bit equality.
"""

import math

import numpy as np

from interfacelab.models import _rng

MASK = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
INDEX_MULT = 0xD1B54A32D192ED03


def splitmix64_mix(z: int) -> int:
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def splitmix64_outputs(x: int, n: int) -> list[int]:
    out = []
    for _ in range(n):
        x = (x + GOLDEN) & MASK
        out.append(splitmix64_mix(x))
    return out


def rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (64 - k))) & MASK


class Xoshiro256ss:
    """xoshiro256** with a Python-int state."""

    def __init__(self, state):
        self.s = [int(v) & MASK for v in state]

    @classmethod
    def from_stream(cls, seed: int, index: int) -> "Xoshiro256ss":
        key = splitmix64_mix(splitmix64_mix((seed + GOLDEN) & MASK) ^ ((index * INDEX_MULT) & MASK))
        return cls(splitmix64_outputs(key, 4))

    def next_u64(self) -> int:
        s = self.s
        result = (rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return result

    def uniform_co(self) -> float:
        return float(self.next_u64() >> 11) * 2.0**-53

    def uniform_oc(self) -> float:
        return (float(self.next_u64() >> 11) + 1.0) * 2.0**-53

    def normal(self) -> float:
        """256-layer ziggurat, Marsaglia (1964) tail: written the textbook way (nested loop)."""
        kn, wn, fn = _rng.ZIG_NORMAL
        r = _rng.ZIG_NORMAL_R
        while True:
            u = self.next_u64()
            i = u & 0xFF
            sign = -1.0 if (u >> 8) & 1 else 1.0
            j = u >> 11
            x = float(j) * float(wn[i])
            if j < int(kn[i]):
                return sign * x
            if i == 0:
                while True:
                    xt = -math.log(self.uniform_oc()) / r
                    yt = -math.log(self.uniform_oc())
                    if yt + yt > xt * xt:
                        return sign * (r + xt)
            if float(fn[i]) + self.uniform_co() * (float(fn[i - 1]) - float(fn[i])) < math.exp(
                -0.5 * x * x
            ):
                return sign * x

    def exponential_and_sign(self) -> tuple[float, float]:
        ke, we, fe = _rng.ZIG_EXP
        while True:
            u = self.next_u64()
            i = u & 0xFF
            sign = -1.0 if (u >> 8) & 1 else 1.0
            j = u >> 11
            x = float(j) * float(we[i])
            if j < int(ke[i]):
                return x, sign
            if i == 0:
                return _rng.ZIG_EXP_R - math.log(self.uniform_oc()), sign
            if float(fe[i]) + self.uniform_co() * (float(fe[i - 1]) - float(fe[i])) < math.exp(-x):
                return x, sign

    def exponential(self) -> float:
        return self.exponential_and_sign()[0]

    def laplace(self) -> float:
        x, sign = self.exponential_and_sign()
        return sign * x


def truncated_normal_signed(rng: Xoshiro256ss, a: float, robert: bool) -> float:
    """+-(z - a), z ~ N(0, 1) | z >= a."""
    if not robert:
        while True:
            z = rng.normal()
            if z >= a:
                return z - a
            if z <= -a:
                return z + a
    alpha = 0.5 * (a + math.sqrt(a * a + 4.0))
    while True:
        e, sign = rng.exponential_and_sign()
        t = e / alpha
        d = a + t - alpha
        half_d2 = 0.5 * d * d
        u = rng.uniform_co()
        if u < 1.0 - half_d2 or u < math.exp(-half_d2):
            return sign * t


def bridge_exact(
    potential,
    *,
    kt,
    gamma=0.0,
    cusp=0.0,
    length,
    samples,
    seed=0,
    first_sample=0,
    robert_from_a=0.25,
):
    """Pinned walk h(y) = S_y - (y / L) S_L of iid equilibrium slopes."""
    out = np.empty((samples, length))
    for n in range(samples):
        rng = Xoshiro256ss.from_stream(seed, first_sample + n)
        if potential == "harmonic":
            sigma = math.sqrt(kt / gamma)

            def draw(rng=rng, sigma=sigma):
                return sigma * rng.normal()
        elif potential == "cusp":
            scale = kt / cusp

            def draw(rng=rng, scale=scale):
                return scale * rng.laplace()
        else:
            sigma = math.sqrt(kt / gamma)
            a = cusp / math.sqrt(gamma * kt)
            robert = a >= robert_from_a

            def draw(rng=rng, sigma=sigma, a=a, robert=robert):
                return sigma * truncated_normal_signed(rng, a, robert)

        acc = 0.0
        for y in range(length):
            out[n, y] = acc
            acc += draw()
        slope = acc / length
        for y in range(length):
            out[n, y] -= y * slope
    return out


def _energy_over_kt(s, cusp, gamma, kt):
    return (cusp * abs(s) + 0.5 * gamma * s * s) * (1.0 / kt)


def _force(s, cusp, gamma):
    if s > 0.0:
        return -cusp - gamma * s
    if s < 0.0:
        return cusp - gamma * s
    return 0.0


def bridge_langevin(
    potential,
    *,
    kt,
    gamma=0.0,
    cusp=0.0,
    length,
    samples,
    seed=0,
    first_sample=0,
    relax=8.0,
    inner_dt=0.05,
    return_end=False,
):
    """Landau relaxation of the slope (MALA) and the exact discrete bridge transition.

    With ``return_end`` also returns h(L) of every sample (exactly 0).
    """
    from interfacelab.models.bridge import slope_relaxation_time

    n_inner = max(1, round(relax / inner_dt))
    dt = relax * slope_relaxation_time(potential, kt=kt, gamma=gamma, cusp=cusp) / n_inner
    noise = math.sqrt(2.0 * kt * dt)
    inv_4ktdt = 1.0 / (4.0 * kt * dt)
    out = np.empty((samples, length))
    end = np.empty(samples)
    for n in range(samples):
        rng = Xoshiro256ss.from_stream(seed, first_sample + n)
        s = 0.0
        h = 0.0
        for y in range(length):
            out[n, y] = h
            e_s = _energy_over_kt(s, cusp, gamma, kt)
            f_s = _force(s, cusp, gamma)
            for _ in range(n_inner):
                kick = noise * rng.normal()
                sp = s + f_s * dt + kick
                e_p = _energy_over_kt(sp, cusp, gamma, kt)
                f_p = _force(sp, cusp, gamma)
                back = s - sp - f_p * dt
                log_alpha = (e_s - e_p) - (back * back - kick * kick) * inv_4ktdt
                if log_alpha >= 0.0 or math.log(rng.uniform_oc()) < log_alpha:
                    s, e_s, f_s = sp, e_p, f_p
            remaining = length - y
            h = h - h / remaining + math.sqrt((remaining - 1.0) / remaining) * s
        end[n] = h
    return (out, end) if return_end else out
