"""The MuJoCo plant: stepping, sensor readout, perturbations, fault detection."""
