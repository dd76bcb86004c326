"""Parts from CAD files: `plancc part import` (docs/part-format.md, "Your own
part from CAD").

One module per format reads a drawing into contours or a solid: `dxf`
(ezdxf), `svg` (svgelements), `stl` (trimesh, scipy's qhull for the resting
faces). `contours` flattens curves, chains open pieces into closed contours,
finds the outline and its holes and merges collinear points; `lamina` gives
the mass properties of a lamina with holes; `importer` turns either into a
part.json document that plancc.formats.partfile accepts.

This package imports its readers lazily: `lamina` needs only numpy.
"""
