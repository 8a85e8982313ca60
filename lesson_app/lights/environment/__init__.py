"""Environment maps and the lights they become (docs/lecture.md, slides 2.2 and 2.6): the map on
the CPU (cube.py), its built-in skies (skies.py) and OpenEXR files (envfile.py), loaded and
written (envmap.py); the split into area lights (split.py), kept between commands
(split_store.py), drawn (split_picture.py) and sized by what it buys (light_groups.py); and
each light as the renderer shades it (lighting.py)."""
