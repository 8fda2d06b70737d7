# The default trajectory: 0 -> 75° -> -45° -> 0, moves up to ~3.8 rad/s, 1-1.5 s plateaus.
name: default_rest_move
preset: rest_move
