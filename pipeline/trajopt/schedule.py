"""Each gait's fixed contact sequence for the trajectory optimum, read off the simulation's own gait law.

A gait of the study (``controller.gait.Gait``: pattern, duty factor, phase shift, lead) fixes which feet
are down in which order over a stride; its timing does not matter here beyond that order, because the
programme frees every phase's duration.  ``contact_sequence`` cuts the stride at every touchdown and
lift-off into phases of constant support, starting at FR's touchdown, in the legs' order FR, FL, RR, RL.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller.gait import Gait, leg_phase

#: a phase's support: one flag per leg (FR, FL, RR, RL), True where the foot is down
Support = tuple[bool, bool, bool, bool]


@dataclass(frozen=True)
class Phase:
    support: Support
    fraction: float  # of the nominal gait's stride: the programme's first guess of the phase's duration

    @property
    def name(self) -> str:
        from robot.constants import LEGS

        down = [leg for leg, s in zip(LEGS, self.support, strict=True) if s]
        return "+".join(down) if down else "flight"


def contact_sequence(gait: Gait) -> tuple[Phase, ...]:
    """The phases of constant support of ``gait`` over one stride from FR's touchdown."""
    periodic = gait.periodic()
    o0 = periodic.offsets[0]
    cuts = {0.0, 1.0}
    for o, d in zip(periodic.offsets, periodic.duty_factors, strict=True):
        cuts.add(round((o - o0) % 1.0, 12))
        cuts.add(round((o - o0 + d) % 1.0, 12))
    edges = sorted(cuts)
    phases: list[Phase] = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b - a < 1e-9:
            continue
        t = (0.5 * (a + b) + o0) * periodic.stride_duration
        support = tuple(
            bool(leg_phase(t, periodic.stride_duration, o, d)[0])
            for o, d in zip(periodic.offsets, periodic.duty_factors, strict=True)
        )
        if phases and phases[-1].support == support:
            phases[-1] = Phase(support, phases[-1].fraction + b - a)
        else:
            phases.append(Phase(support, b - a))
    if len(phases) > 1 and phases[-1].support == phases[0].support:
        raise ValueError(f"the {gait.pattern}'s stride does not start at a touchdown")
    return tuple(phases)


def touchdowns(phases: tuple[Phase, ...], k: int) -> tuple[int, ...]:
    """The legs that land at the start of phase ``k`` (after phase k - 1, the last phase before the first)."""
    before, now = phases[k - 1].support, phases[k].support
    return tuple(leg for leg in range(4) if now[leg] and not before[leg])
