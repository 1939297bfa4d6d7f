"""File formats at the edge: DXF, SVG and JSON <-> the model."""
