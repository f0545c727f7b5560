"""Stage envs: the shipped MJCFs driven as a controller drives them (issue 27): random held
controls (held_controls) and a Gymnasium reaching environment on the MuJoCo-muscle file
(reaching; needs the `[rl]` extra). May import errors, names, io, model (and every earlier
stage); cli may import it."""
