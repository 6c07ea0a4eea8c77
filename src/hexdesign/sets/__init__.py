"""Exact planar sets of the (R1, r1) plane and their polygons.

* :mod:`~hexdesign.sets.geoms`: the shared vocabulary (the empty region, bounds);
* :mod:`~hexdesign.sets.planar`: quadratic sets ``|L x + m|^2 <= rho^2`` (ellipses,
  strips, half-planes), their classification and inscribed/circumscribed polygons;
* :mod:`~hexdesign.sets.arcs`: intersections of ellipses from their exact arcs;
* :mod:`~hexdesign.sets.conics`: conic sections of joint cones;
* :mod:`~hexdesign.sets.overlay`: robust GEOS overlays (snap rounding, retries);
* :mod:`~hexdesign.sets.linalg`: small blocked matrix products;
* :mod:`~hexdesign.sets.threads`: independent chunks of work drawn on several threads.

Imports only :mod:`hexdesign.model`.
"""
