"""Vision: the paper's towel grasp-point pipeline on the synthetic RGB-D camera."""
