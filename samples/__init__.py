"""Sample seed-meter drawings (DXF), their parametric generator and sample scenes.

`samples.generate` writes the drawings (`python -m samples.generate`); `samples/README.md` documents
the layer convention, every generator parameter and the design assumptions.
"""

__all__: list[str] = []
