"""Race what you trained: a line-up of saved models, the pursuit driver and you, one car
each (lineup.py); lap times and standings (lap_times.py); a race's finish and results, in
the window or headless (race.py); your ghost, the best lap you drove (ghost.py)."""
