//! Evaluation of a trained CAJun policy (thesis §5.5): distance after 6 jumps at a 1 m command,
//! the alternating 1.0 / 0.3 m response, a gap sweep and a payload sweep.
