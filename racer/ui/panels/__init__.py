"""What the window draws in window px on top of the world: the race page's panels (the
HUD, the leaderboard, the live chart, the minimap, the network view, placed together by
``race_panels.py``) and the overlay that any page may show (the F1 help, a plot, the
countdown, the results)."""
