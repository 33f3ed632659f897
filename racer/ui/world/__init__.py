"""The race's world as the window draws it, in world px (x right, y up): the track, the
cars, the debug view (``render.py``, gathered per race in ``scene.py``), the camera that
maps the world onto the window (``camera.py``), the triangles and shader they are drawn
with (``mesh.py``) and text that stands in the world (``worldtext.py``)."""
