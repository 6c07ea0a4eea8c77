"""What hexdesign writes: GeoJSON (:mod:`~hexdesign.outputs.geojson`), safe file writes
(:mod:`~hexdesign.outputs.files`), matplotlib figures (:mod:`~hexdesign.outputs.plotting`)
and the HTML report (:mod:`~hexdesign.outputs.report`).

The floor above :mod:`hexdesign.design`: outputs draw and write results, they do not
compute regions of their own.
"""
