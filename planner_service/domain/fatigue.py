"""Fatigue and recovery within a mission: the dose of recent work a person carries, in seconds.

The model is the three-compartment muscle fatigue model with rest recovery (Xia & Frey-Law 2008,
"A theoretical approach for modeling peripheral muscle fatigue and recovery", J. Biomech. 41;
the rest multiplier of Looft, Herkert & Frey-Law 2018, J. Biomech. 77), linearised for the light,
intermittent work of pick and place. Under a steady load L (a fraction of the maximum) the fatigued
share of the muscle, M_F, grows as dM_F/dt = F L - R M_F while working and recovers as
dM_F/dt = -r R M_F at rest. So M_F = F L D, where the *dose* D follows

    working for w seconds:  D <- D e^{-R w} + (1 - e^{-R w}) / R
    resting for s seconds:  D <- D e^{-r R s}

(exponential fatigue while working and exponential recovery at rest, as in Konz's work-rest
guidance and Jaber, Givi & Neumann's fatigue-recovery model, 2013). A person who keeps their effort
relative to what they have left moves 1 / (1 - M_F) times slower, about 1 + F L D: the log of
their pace drifts by `rate * D / 60` with `rate = 60 F L` per minute of dose, the rate each person's
model learns (duration_model.py).

The constants are the shoulder's, the joint a reach across the table loads most: R = 0.00168 /s
(Frey-Law, Looft & Heitsman 2012, J. Biomech. 45: the optimal recovery rate for the shoulder; its F
is 0.00058 /s), and r = 15 (Looft & Frey-Law 2020, J. Biomech. 106: r = 15 fits shoulder flexion
better than 30). The prior on the rate takes L = 0.15 for light blocks held at arm's length:
60 x 0.00058 x 0.15 = 0.0052 per minute. Its spread, 0.1 per minute, keeps what the same paper's
other joints and other loads give within two spreads: from the shoulder at 5 % (0.0017) to the
ankle (F = 0.00589 /s) at 50 % (0.18). In the conjugate filter the rate's prior is worth
(sigma_ref / 0.1)^2, about one task-minute^2 of spread in the dose (sigma_ref ~ 0.1 is the world
model's spread of a task): a mission with a minute of the person's work outweighs it.

A mission starts rested (D = 0): missions are minutes apart, and 2 minutes of rest take 98 % of
the dose away (e^{-15 x 0.00168 x 120}). Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = ["PRIOR_RATE_PER_MIN", "PRIOR_RATE_SD_PER_MIN", "RECOVERY_PER_S", "REST_MULTIPLIER", "after_rest", "after_work", "doses"]

RECOVERY_PER_S = 0.00168  # R, the shoulder's (Frey-Law et al. 2012)
REST_MULTIPLIER = 15.0  # r, recovery at rest over recovery while working (Looft et al. 2018, 2020)
FATIGUE_PER_S = 0.00058  # F, the shoulder's (Frey-Law et al. 2012)
LIGHT_LOAD = 0.15  # L, blocks of a few tens of grams held at arm's length
PRIOR_RATE_PER_MIN = 60 * FATIGUE_PER_S * LIGHT_LOAD  # 0.0052: log-pace per minute of dose
PRIOR_RATE_SD_PER_MIN = 0.1


def after_work(dose_s: float, work_s: float) -> float:
    """The dose after working `work_s` seconds (it saturates at 1 / R, ten minutes)."""
    if work_s <= 0:
        return dose_s
    decay = math.exp(-RECOVERY_PER_S * work_s)
    return dose_s * decay + (1 - decay) / RECOVERY_PER_S


def after_rest(dose_s: float, rest_s: float) -> float:
    """The dose after resting `rest_s` seconds."""
    if rest_s <= 0:
        return dose_s
    return dose_s * math.exp(-REST_MULTIPLIER * RECOVERY_PER_S * rest_s)


def doses(tasks: Iterable[tuple[float | None, float]]) -> list[float]:
    """The dose at the start of each of a person's tasks of one mission, in order, from each task's
    (start on the mission's clock, or None when not known; seconds it took). A gap between one
    task's end and the next one's start is rest; without a start, the task follows the last at once."""
    out = []
    dose, end = 0.0, None
    for start, took_s in tasks:
        if start is not None and end is not None:
            dose = after_rest(dose, start - end)
        out.append(dose)
        dose = after_work(dose, took_s)
        begin = start if start is not None else end
        end = None if begin is None else begin + took_s
    return out
