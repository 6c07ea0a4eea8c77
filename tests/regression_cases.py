"""Problems found by the long random runs that more than one test module needs."""

from __future__ import annotations

from hexdesign.model.problem import Interference, Leg, Problem, Trajectory, Window

__all__ = ["STRIPS_POINT", "two_strips_sharing_an_edge"]

#: A design in the second strip of :func:`two_strips_sharing_an_edge`: links 1 and 2
#: cross there (check_design and the brute force agree: clearance -0.031 at lambda 0.32).
STRIPS_POINT = (113.88768102850938, 8.574248282995873)


def two_strips_sharing_an_edge() -> Problem:
    """Links 1 and 2 cross on two segments whose forbidden strips share an edge up to an ulp.

    GEOS's floating union of the two strips came back as the first alone.
    """
    return Problem(
        (Leg(156.0, 0.0, 0.0, 17.0), Leg(0.0, 1.0, 0.0, 17.0)),
        (
            Trajectory(
                ((0.0, 0.0, 15.0), (1.390625, 0.0, 16.0), (2.390625, 0.0, 16.0)),
                (136.0, 80.00000000000001, -90.0),
            ),
        ),
        euler="XYX",
        interference=Interference(0.0),
        window=Window((0.0, 1401.6945357355), (0.0, 91.45864835195597)),
    )
