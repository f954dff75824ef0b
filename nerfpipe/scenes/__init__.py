"""Procedural NeRF scenes rendered exactly (ray-primitive intersections) in numpy.

Layer 4. Import the submodules (``nerfpipe.scenes.scene``, ``.writer``, ``.make``) directly: this package
re-exports nothing, so a stage's import closure holds only the parts it uses."""
