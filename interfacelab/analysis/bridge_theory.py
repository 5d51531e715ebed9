"""Exact equilibrium predictions of the Brownian-bridge interface model.

Convention (docs/bridge.md, "Model and convention"): one step in y per cell (dy = 1), the
slope s of each unit step in local equilibrium with the per-step surface energy
eps(s) at temperature kT,

* ``"harmonic"``: eps(s) = (gamma / 2) s^2  (paper eq. 5),
* ``"cusp"``: eps(s) = c |s|  (eq. 10),
* ``"combined"``: eps(s) = c |s| + (gamma / 2) s^2  (eq. 13),

so p(s) ~ exp(-eps(s) / kT).  A walk of L independent such slopes pinned to h(0) =
h(L) = 0 has Var h(y) = Var(s) y (L - y) / L, whose mean over the L stored points
y = 0 ... L-1 is <Var> = Var(s) (L^2 - 1) / (6 L); with gamma_eff = kT L / (3 <Var>)
(the paper appendix, eq. 26 read backwards) this gives

    gamma_eff = 2 kT / Var(s) * L^2 / (L^2 - 1),

i.e. 2 gamma (harmonic), c^2 / kT (cusp, eq. 12) and, for the
combined potential, a value 6-40 % above the paper's approximation c^2/kT + 2 gamma
(eq. 14) on the paper's parameter grid.
"""

import math

import numpy as np
from scipy import integrate, special

from interfacelab.errors import InputError
from interfacelab.parameters import POTENTIALS
from interfacelab.validation import require_choice, require_integer, require_positive

#: Above this reduced cusp strength a = c / sqrt(gamma kT) the closed form switches from
#: the erfcx expression (relative rounding ~ 1e-16 a^4) to its asymptotic series.
_SERIES_FROM_A = 10.0


def check_bridge_parameters(potential, kt, gamma, cusp) -> tuple[str, float, float, float]:
    """Validate a potential and its parameters; return ``(potential, kt, gamma, cusp)``.

    ``"harmonic"`` needs gamma > 0 and cusp = 0, ``"cusp"`` needs c > 0 and gamma = 0,
    ``"combined"`` needs both > 0.  A nonzero coefficient that the potential does not
    use is an error rather than silently ignored.

    Raises
    ------
    InputError
        Naming the offending parameter.
    """
    potential = require_choice("potential", potential, POTENTIALS)
    kt = require_positive("kt", kt)
    uses_gamma = potential in ("harmonic", "combined")
    uses_cusp = potential in ("cusp", "combined")
    gamma = (
        require_positive("gamma", gamma) if uses_gamma else _require_zero("gamma", gamma, potential)
    )
    cusp = require_positive("cusp", cusp) if uses_cusp else _require_zero("cusp", cusp, potential)
    return potential, kt, gamma, cusp


def _require_zero(name: str, value, potential: str) -> float:
    v = require_positive(name, value, strict=False)
    if v != 0.0:
        raise InputError(
            f"`{name}` must be 0 for the {potential} potential (it has no {name} term); "
            f"got {value!r}",
            option=name,
        )
    return v


def check_length(length) -> int:
    """Return ``length`` as an int if it is an integer >= 2, else raise :class:`InputError`."""
    return require_integer("length", length, 2)


# ----------------------------------------------------------------------------- slope variance


def _reduced_cusp(kt: float, gamma: float, cusp: float) -> float:
    """a = c / sqrt(gamma kT): the truncation point of the standardised |s| distribution."""
    return cusp / math.sqrt(gamma * kt)


def _combined_variance_closed(kt: float, gamma: float, cusp: float) -> float:
    """Var(s) of the combined potential in closed form.

    |s| / sigma = z - a with z ~ N(0, 1) truncated to z >= a, sigma^2 = kT / gamma,
    a = c / sqrt(gamma kT), so Var(s) = sigma^2 E[(z - a)^2 | z >= a] and

        E[(z - a)^2 | z >= a] = 1 + a^2 - a lambda(a),  lambda(a) = sqrt(2/pi) / erfcx(a / sqrt 2)

    (lambda the inverse Mills ratio).  For a > 10 the cancellation in 1 + a^2 - a lambda
    costs ~ a^4 ulps, so Var(s) = (kT / c)^2 G(a) with the asymptotic series

        G(a) = sum_k (-1)^k (2k+2)! / (2^k k! a^2k) / sum_k (-1)^k (2k)! / (2^k k! a^2k)

    (E[u^2] for the density ~ exp(-u - u^2 / (2 a^2)), u = a (z - a)), summed until the
    terms fall below 1e-18 relative or stop decreasing (the series diverges; its
    smallest term is ~ exp(-a^2 / 2) < 1e-21 here).  G -> 2 as a -> infinity: the
    cusp limit 2 (kT / c)^2.
    """
    a = _reduced_cusp(kt, gamma, cusp)
    if a <= _SERIES_FROM_A:
        mills_inv = math.sqrt(2.0 / math.pi) / special.erfcx(a / math.sqrt(2.0))
        return kt / gamma * (1.0 + a * a - a * mills_inv)
    inv_a2 = 1.0 / (a * a)
    num = 0.0
    den = 0.0
    term = 1.0  # (-1)^k (2k - 1)!! / a^2k = (-1)^k (2k)! / (2^k k! a^2k)
    previous = math.inf
    for k in range(200):
        num_term = term * (2 * k + 1) * (2 * k + 2)
        if abs(num_term) >= previous:
            break
        num += num_term
        den += term
        if abs(num_term) < 1e-18 * abs(num):
            break
        previous = abs(num_term)
        term *= -(2 * k + 1) * inv_a2
    scale = kt / cusp
    return scale * scale * num / den


def _combined_variance_quad(kt: float, gamma: float, cusp: float) -> float:
    """Var(s) of the combined potential by quadrature over t = |s| / sigma >= 0.

    Var(s) = sigma^2 int t^2 exp(-a t - t^2/2) dt / int exp(-a t - t^2/2) dt, integrated
    in u = (a + 1) t so that the integrand's width is of order 1 for any a.
    """
    a = _reduced_cusp(kt, gamma, cusp)
    w = 1.0 / (a + 1.0)
    ratio = _moment_ratio_quad(lambda u: math.exp(-a * w * u - 0.5 * (w * u) ** 2))
    sigma_w = math.sqrt(kt / gamma) * w
    return sigma_w * sigma_w * ratio


def _moment_ratio_quad(f) -> float:
    """int_0^inf u^2 f(u) du / int_0^inf f(u) du by quadrature."""
    opts = {"epsabs": 0.0, "epsrel": 1e-13, "limit": 200}
    m2, _ = integrate.quad(lambda u: u * u * f(u), 0.0, np.inf, **opts)
    m0, _ = integrate.quad(f, 0.0, np.inf, **opts)
    return m2 / m0


def slope_variance(
    potential: str, *, kt: float, gamma: float = 0.0, cusp: float = 0.0, method: str = "quad"
) -> float:
    """Variance of one unit-step slope s under p(s) ~ exp(-eps(s) / kT).

    Parameters
    ----------
    potential : {"harmonic", "cusp", "combined"}
        eps(s) = (gamma/2) s^2, c |s|, or c |s| + (gamma/2) s^2 (paper eqs.
        eqs. 5, 10, 13 per unit y).
    kt : float
        Temperature kT (energy), > 0.
    gamma : float, optional
        Harmonic coefficient (energy per length), > 0 for harmonic and combined, else 0.
    cusp : float, optional
        Cusp coefficient c (energy), > 0 for cusp and combined, else 0.
    method : {"quad", "closed"}, optional
        ``"quad"``: scipy.integrate.quad of the standardised density;
        ``"closed"``: kT / gamma, 2 (kT / c)^2, or for combined
        (kT / gamma) (1 + a^2 - a lambda(a)) with a = c / sqrt(gamma kT) and
        lambda(a) = sqrt(2/pi) / erfcx(a / sqrt 2) (|s| is N(-c/gamma, kT/gamma)
        truncated to [0, inf)).  The two agree to ~1e-13 relative.

    Returns
    -------
    float
        Var(s) (length^2 per unit length^2: s is dimensionless).

    Examples
    --------
    >>> slope_variance("harmonic", kt=0.01, gamma=0.02)
    0.5
    >>> round(slope_variance("cusp", kt=0.01, cusp=0.02, method="closed"), 12)
    0.5
    """
    potential, kt, gamma, cusp = check_bridge_parameters(potential, kt, gamma, cusp)
    if method not in ("quad", "closed"):
        raise InputError(f"`method` must be one of quad, closed; got {method!r}", option="method")
    if potential == "harmonic":
        if method == "closed":
            return kt / gamma
        return kt / gamma * _moment_ratio_quad(lambda u: math.exp(-0.5 * u * u))
    if potential == "cusp":
        scale = kt / cusp
        if method == "closed":
            return 2.0 * scale * scale
        return scale * scale * _moment_ratio_quad(lambda u: math.exp(-u))
    if method == "closed":
        return _combined_variance_closed(kt, gamma, cusp)
    return _combined_variance_quad(kt, gamma, cusp)


def predict_gamma_eff(
    potential: str, *, kt: float, gamma: float = 0.0, cusp: float = 0.0, length=None
) -> float:
    """Exact equilibrium gamma_eff = 2 kT / Var(s) of the bridge, optionally for finite L.

    With ``length`` = L the pinned-walk factor L^2 / (L^2 - 1) is included: it is what
    ``fit_bridge`` measures on L stored points y = 0 ... L-1 (see module docstring).
    Harmonic gives 2 gamma, cusp c^2 / kT (paper eq. 12), combined
    the exact value that eq. 14 approximates.

    Parameters
    ----------
    potential, kt, gamma, cusp
        As in :func:`slope_variance`.
    length : int, optional
        Number of unit steps L >= 2 of the bridge; None for L -> infinity.

    Returns
    -------
    float
        gamma_eff (energy per length).
    """
    var = slope_variance(potential, kt=kt, gamma=gamma, cusp=cusp, method="closed")
    value = 2.0 * float(kt) / var
    if length is not None:
        n = check_length(length)
        value *= n * n / (n * n - 1.0)
    return value


def predict_gamma_eff_paper(
    potential: str, *, kt: float, gamma: float = 0.0, cusp: float = 0.0
) -> float:
    """The paper's gamma_eff: c^2 / kT + 2 gamma (eq. 14).

    Harmonic: 2 gamma (the appendix, eq. 26, in this convention);
    cusp: c^2 / kT (eq. 12).  Exact for those two; for the combined
    potential it is 6-40 % below :func:`predict_gamma_eff` on the paper's grid.
    """
    potential, kt, gamma, cusp = check_bridge_parameters(potential, kt, gamma, cusp)
    return cusp * cusp / kt + 2.0 * gamma


def predict_variance_profile(
    potential: str, *, kt: float, gamma: float = 0.0, cusp: float = 0.0, length
) -> np.ndarray:
    """Var h(y) = Var(s) y (L - y) / L at y = 0 ... L-1.

    The bridge profile of the paper's eq. 25, with
    2D replaced by the slope variance (exact for any slope law with finite variance).

    Returns
    -------
    (L,) ndarray of float64
    """
    n = check_length(length)
    var = slope_variance(potential, kt=kt, gamma=gamma, cusp=cusp, method="closed")
    y = np.arange(n, dtype=np.float64)
    return var * y * (n - y) / n
