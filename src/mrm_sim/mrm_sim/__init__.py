"""The simulated plant (Pinocchio model from mrm_description, integrators, sensors) and the human, plus the sim_bridge node."""
