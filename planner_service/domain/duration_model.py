"""A person's learned duration model: how much slower or faster than the world's model they work,
and how much they vary, learned from the tasks they finished.

What is learned, and why per task against the world's model (not per therblig): the world's model
(durations.py) already gives every task's mean from its therbligs and its distances, but a person's
`done` event reports only the whole task's time, never its therbligs. Per-therblig parameters cannot
be told apart from task totals, and a separate model per task kind or distance would split few
observations many ways. So each person has one model of the *log-ratio* of a task's observed time to
the world model's mean for that very task,

    x = log(took_s / mean_s) ~ Normal(mu, sigma^2),

i.e. log-normal task durations whose median scales with the world model's mean (the distances and
task kind enter through it) by a learned pace exp(mu), with a learned spread sigma.

The unknown (mu, sigma^2) carry the conjugate normal-inverse-gamma prior NIG(mu0, kappa0, alpha0,
beta0) (Murphy 2007, "Conjugate Bayesian analysis of the Gaussian distribution", sec. 6): sigma^2 ~
InvGamma(alpha0, beta0), mu | sigma^2 ~ Normal(mu0, sigma^2 / kappa0). Each observation updates it in
closed form, and the posterior predictive of the next task's x is a Student-t with 2*alpha_n degrees of
freedom, location mu_n and scale sqrt(beta_n (kappa_n + 1) / (alpha_n kappa_n)) (Murphy eq. 100-101).
The plan books the task's p_min quantile of that predictive, mean_s * exp(t_quantile(p_min)), the
chance constraint of Lippi et al. taken under the learned model.

The prior comes from the world's model of the person (HumanTiming): its coefficient of variation for
a reference task (transports of REFERENCE_TRANSPORT_M) gives sigma_ref^2 = log(1 + cv^2) as the prior
mean of sigma^2, and mu0 = -sigma_ref^2 / 2 puts the prior's expected duration on the world's mean.
kappa0 = 1 (the world's guess of a person's pace is worth one task of theirs) and alpha0 = 4 (its
spread is worth 2 * alpha0 = 8 tasks) let a person's own times take over within a mission.

Fatigue within a mission (fatigue.py): a person's log-ratio drifts with the dose of work they
carry at the task's start, d in minutes (work adds to it, rest takes it away),

    x = m + r d + eps,   eps ~ Normal(0, sigma^2),

m the log-pace when rested, r the person's fatigue rate per minute of dose. (m, r) is the state
of a Kalman filter on log-pace whose observation row is h = (1, d); sigma^2 is unknown and learned
with it, the conjugate normal-inverse-gamma linear regression (West & Harrison 1997, "Bayesian
Forecasting and Dynamic Models", sec. 4.5: the dynamic linear model with unknown observational
variance, here with no evolution noise, since m and r are a person's, not a day's):

    prior   (m, r) | sigma^2 ~ Normal(b0, sigma^2 V0),  sigma^2 ~ InvGamma(alpha0, beta0)
    update  e = x - h.b,  q = 1 + h'Vh,  k = Vh / q
            b <- b + k e,  V <- V - k k' q,  alpha <- alpha + 1/2,  beta <- beta + e^2 / (2 q)
    predict x at dose d: Student-t(2 alpha, h.b, sqrt(beta / alpha * (1 + h'Vh)))

b0 = (mu0, r0) and V0 = diag(1 / kappa0, (s_r / sigma_ref)^2): the NIG prior above for m (its
marginal is exactly NIG(mu, kappa, alpha, beta) with kappa = 1 / V[0][0], which `posterior` shows),
and the literature's rate r0 with spread s_r for r (fatigue.py). With every dose 0 the filter is the
NIG update above, step for step.

Until a person has an observation, their booking is the world model's exactly (mean + sigma *
Phi^-1(p_min), durations.py): a plan without a store, or with a store that has not seen them, books
as before. Observations are kept as (took_s, mean_s, dose) triples, so the posterior is always the
prior updated by them in order (and a reset forgets them).

Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

from .fatigue import PRIOR_RATE_PER_MIN, PRIOR_RATE_SD_PER_MIN, RECOVERY_PER_S, REST_MULTIPLIER
from .world import HumanTiming

__all__ = ["KAPPA0", "ALPHA0", "REFERENCE_TRANSPORT_M", "DurationModel", "NormalInverseGamma", "Observation",
           "PaceFilter", "StudentT", "prior_from_timing"]

KAPPA0 = 1.0
ALPHA0 = 4.0
REFERENCE_TRANSPORT_M = 0.3  # a typical hand travel per transport on the lab table


@dataclass(frozen=True)
class StudentT:
    """A location-scale Student-t."""

    df: float
    loc: float
    scale: float

    def cdf(self, x: float) -> float:
        return _t_cdf((x - self.loc) / self.scale, self.df)

    def quantile(self, p: float) -> float:
        if not 0 < p < 1:
            raise ValueError(f"a quantile needs 0 < p < 1, not {p}")
        return self.loc + self.scale * _t_quantile(p, self.df)


@dataclass(frozen=True)
class NormalInverseGamma:
    """NIG(mu, kappa, alpha, beta) over the mean and variance of a normal."""

    mu: float
    kappa: float
    alpha: float
    beta: float

    def __post_init__(self) -> None:
        if not (self.kappa > 0 and self.alpha > 0 and self.beta > 0) or not math.isfinite(self.mu):
            raise ValueError(f"not a normal-inverse-gamma: {self}")

    def updated(self, xs: Iterable[float]) -> NormalInverseGamma:
        """The posterior after observing xs (Murphy 2007, eq. 85-89), one batch in closed form."""
        xs = list(xs)
        n = len(xs)
        if n == 0:
            return self
        mean = sum(xs) / n
        squares = sum((x - mean) ** 2 for x in xs)
        kappa = self.kappa + n
        return NormalInverseGamma(
            mu=(self.kappa * self.mu + n * mean) / kappa,
            kappa=kappa,
            alpha=self.alpha + n / 2,
            beta=self.beta + squares / 2 + self.kappa * n * (mean - self.mu) ** 2 / (2 * kappa),
        )

    def predictive(self) -> StudentT:
        """The posterior predictive of the next observation (Murphy 2007, eq. 100)."""
        return StudentT(2 * self.alpha, self.mu, math.sqrt(self.beta * (self.kappa + 1) / (self.alpha * self.kappa)))

    @property
    def expected_variance(self) -> float:
        return self.beta / (self.alpha - 1) if self.alpha > 1 else math.inf

    def to_json(self) -> dict[str, float]:
        return {"mu": self.mu, "kappa": self.kappa, "alpha": self.alpha, "beta": self.beta}


@dataclass(frozen=True)
class PaceFilter:
    """The Kalman filter on log-pace with a fatigue term (the module's text): state mean b = (m, r),
    its covariance V in units of sigma^2, and the inverse-gamma (alpha, beta) of sigma^2."""

    b: tuple[float, float]
    v: tuple[tuple[float, float], tuple[float, float]]
    alpha: float
    beta: float

    @classmethod
    def prior(cls, base: NormalInverseGamma, rate_per_min: float = PRIOR_RATE_PER_MIN,
              rate_sd_per_min: float = PRIOR_RATE_SD_PER_MIN) -> PaceFilter:
        # V's rate entry is in units of sigma^2: the prior's expected sigma^2 makes its spread rate_sd.
        v_rate = rate_sd_per_min**2 / base.expected_variance
        return cls((base.mu, rate_per_min), ((1 / base.kappa, 0.0), (0.0, v_rate)), base.alpha, base.beta)

    def _hv(self, dose_min: float) -> tuple[float, float]:
        (a, b), (c, d) = self.v
        return (a + b * dose_min, c + d * dose_min)  # V h, h = (1, dose)

    def updated(self, x: float, dose_min: float) -> PaceFilter:
        vh = self._hv(dose_min)
        q = 1 + vh[0] + dose_min * vh[1]
        e = x - (self.b[0] + dose_min * self.b[1])
        k = (vh[0] / q, vh[1] / q)
        (a, b), (c, d) = self.v
        return PaceFilter((self.b[0] + k[0] * e, self.b[1] + k[1] * e),
                          ((a - k[0] * k[0] * q, b - k[0] * k[1] * q), (c - k[1] * k[0] * q, d - k[1] * k[1] * q)),
                          self.alpha + 0.5, self.beta + e * e / (2 * q))

    def predictive(self, dose_min: float = 0.0) -> StudentT:
        vh = self._hv(dose_min)
        spread = 1 + vh[0] + dose_min * vh[1]
        return StudentT(2 * self.alpha, self.b[0] + dose_min * self.b[1], math.sqrt(self.beta / self.alpha * spread))

    def baseline(self) -> NormalInverseGamma:
        """The marginal of the rested log-pace m and sigma^2: a NIG."""
        return NormalInverseGamma(self.b[0], 1 / self.v[0][0], self.alpha, self.beta)

    @property
    def rate_sd_per_min(self) -> float:
        """The spread of the fatigue rate's marginal (a Student-t): its scale times sqrt(df / (df - 2))."""
        scale2 = self.beta / self.alpha * self.v[1][1]
        df = 2 * self.alpha
        return math.sqrt(scale2 * df / (df - 2)) if df > 2 else math.inf


@dataclass(frozen=True)
class Observation:
    """One finished task: how long it took, what the world's model gave as its mean, and the dose
    of work the person carried when it started, in minutes (fatigue.py; 0: rested)."""

    took_s: float
    mean_s: float
    dose_min: float = 0.0

    @property
    def log_ratio(self) -> float:
        return math.log(self.took_s / self.mean_s)

    @property
    def usable(self) -> bool:
        return (self.took_s > 0 and self.mean_s > 0 and math.isfinite(self.took_s) and math.isfinite(self.mean_s)
                and math.isfinite(self.dose_min) and self.dose_min >= 0)


def reference_cv(timing: HumanTiming) -> float:
    """The world model's coefficient of variation for a task of three transports of
    REFERENCE_TRANSPORT_M, a grasp and a release (durations.py's decomposition)."""
    t_mean = timing.transport_base.mean_s + REFERENCE_TRANSPORT_M / timing.hand_speed_m_s
    t_sigma = math.hypot(timing.transport_base.sigma_s,
                         timing.transport_sigma_fraction * REFERENCE_TRANSPORT_M / timing.hand_speed_m_s)
    mean = 3 * t_mean + timing.grasp.mean_s + timing.release.mean_s
    sigma = math.sqrt(3 * t_sigma**2 + timing.grasp.sigma_s**2 + timing.release.sigma_s**2)
    return sigma / mean if mean > 0 else 0.0


def prior_from_timing(timing: HumanTiming) -> NormalInverseGamma:
    """The world's model of a person as a NIG prior on their log-ratio (see the module's text)."""
    variance = max(math.log1p(reference_cv(timing) ** 2), 1e-6)
    return NormalInverseGamma(mu=-variance / 2, kappa=KAPPA0, alpha=ALPHA0, beta=variance * (ALPHA0 - 1))


@dataclass(frozen=True)
class DurationModel:
    """One person's model: the prior, what was observed, and the posterior they give."""

    prior: NormalInverseGamma
    p_min: float
    observations: tuple[Observation, ...] = ()
    rate_prior: tuple[float, float] = (PRIOR_RATE_PER_MIN, PRIOR_RATE_SD_PER_MIN)  # the fatigue rate's mean, spread
    posterior: NormalInverseGamma = field(init=False)  # the rested log-pace's marginal (the filter's)
    filter: PaceFilter = field(init=False)

    def __post_init__(self) -> None:
        kept = tuple(o for o in self.observations if o.usable)
        state = PaceFilter.prior(self.prior, *self.rate_prior)
        for o in kept:
            state = state.updated(o.log_ratio, o.dose_min)
        object.__setattr__(self, "observations", kept)
        object.__setattr__(self, "filter", state)
        object.__setattr__(self, "posterior", state.baseline())

    @classmethod
    def from_timing(cls, timing: HumanTiming, observations: Iterable[Observation] = ()) -> DurationModel:
        return cls(prior_from_timing(timing), timing.p_min, tuple(observations))

    @property
    def learned(self) -> bool:
        """Whether it has seen the person at all: until then the world's model books their tasks."""
        return bool(self.observations)

    def observe(self, observation: Observation) -> DurationModel:
        return DurationModel(self.prior, self.p_min, (*self.observations, observation), self.rate_prior)

    def booked_factor(self, p_min: float | None = None, dose_min: float = 0.0) -> float:
        """A task's booking over the world model's mean: exp of the predictive's p_min quantile, for
        a task started carrying `dose_min` minutes of dose (0: rested)."""
        return math.exp(self.filter.predictive(dose_min).quantile(self.p_min if p_min is None else p_min))

    def booked_s(self, mean_s: float, p_min: float | None = None, dose_min: float = 0.0) -> float:
        return mean_s * self.booked_factor(p_min, dose_min)

    def pace(self, dose_min: float = 0.0) -> float:
        """The posterior's median duration over the world model's mean, exp(m + r d): rested by default."""
        return math.exp(self.filter.b[0] + dose_min * self.filter.b[1])

    @property
    def fatigue_rate_per_min(self) -> float:
        """The posterior mean of the fatigue rate r: log-pace per minute of dose."""
        return self.filter.b[1]

    def to_json(self) -> dict[str, Any]:
        """What `GET /v1/agents/{id}` shows as its `model`."""
        predictive = self.posterior.predictive()
        return {
            "kind": "log-normal task duration over the world model's mean, normal-inverse-gamma prior",
            "p_min": self.p_min,
            "prior": self.prior.to_json(),
            "posterior": self.posterior.to_json(),
            "observations": len(self.observations),
            "pace": round(self.pace(), 4),
            "booked_factor": round(self.booked_factor(), 4) if self.learned else None,
            "predictive": {"df": predictive.df, "loc": predictive.loc, "scale": predictive.scale},
            "recent": [{"took_s": round(o.took_s, 3), "mean_s": round(o.mean_s, 3), "dose_min": round(o.dose_min, 3)}
                       for o in self.observations[-10:]],
            "fatigue": {
                "kind": "log-pace drifts by rate x dose (minutes of work, recovering at rest: domain/fatigue.py); "
                        "a Kalman filter on (rested log-pace, rate)",
                "rate_per_min": round(self.filter.b[1], 6),
                "rate_sd_per_min": round(self.filter.rate_sd_per_min, 6),
                "prior_rate_per_min": self.rate_prior[0],
                "prior_rate_sd_per_min": self.rate_prior[1],
                "recovery_per_s": RECOVERY_PER_S,
                "rest_multiplier": REST_MULTIPLIER,
            },
        }


# --- Student-t, without scipy -----------------------------------------------------------------

def _t_cdf(t: float, df: float) -> float:
    x = df / (df + t * t)
    tail = 0.5 * _betainc(df / 2, 0.5, x)
    return 1 - tail if t > 0 else tail


def _t_quantile(p: float, df: float) -> float:
    """Bisection on the exact CDF, started from the normal quantile's neighbourhood."""
    if p == 0.5:
        return 0.0
    z = NormalDist().inv_cdf(p)
    lo, hi = (min(z, 0.0) * 4 - 1, max(z, 0.0) * 4 + 1)
    while _t_cdf(lo, df) > p:
        lo *= 2
    while _t_cdf(hi, df) < p:
        hi *= 2
    for _ in range(100):
        mid = (lo + hi) / 2
        if _t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-10:
            break
    return (lo + hi) / 2


def _betainc(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta I_x(a, b), by its continued fraction (Lentz's method)."""
    if x <= 0:
        return 0.0
    if x >= 1:
        return 1.0
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x > (a + 1) / (a + b + 2):
        return 1 - _betainc(b, a, 1 - x)
    tiny = 1e-300
    c, d = 1.0, 1 - (a + b) * x / (a + 1)
    d = 1 / (d if abs(d) > tiny else tiny)
    f = d
    for m in range(1, 300):
        for numerator in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                          -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1 + numerator * d
            d = 1 / (d if abs(d) > tiny else tiny)
            c = 1 + numerator / c
            c = c if abs(c) > tiny else tiny
            f *= c * d
        if abs(c * d - 1) < 1e-14:
            break
    return math.exp(log_front) * f / a
