"""Pictures (SVG, PNG) of layouts and free spaces. Sees the model and result types only."""
