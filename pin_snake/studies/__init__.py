"""The studies behind ``pin-snake reproduce``: one script per figure or result of the thesis.

Each runs alone (``python -m pin_snake.studies.planners_ch4 --quick --out DIR``) and returns
its numbers from ``main(argv)``; :func:`pin_snake.reproduce.run_reproduce` runs them all and
sets the thesis's numbers beside ours.  They ship with the package, so ``reproduce`` works from
a wheel.  Not to be confused with :mod:`pin_snake.analysis`, the library of Ch. 3.3 and Ch. 5
analyses (controllability, Lyapunov functions) that these scripts call.
"""
