"""The window's pages, one showing at a time: the picker of brains (``picker.py``, its
settings ``settings.py``), a running session or race (``race.py``) and the track editor
(``editor.py``)."""
