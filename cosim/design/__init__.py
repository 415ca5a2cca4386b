"""Design of the closed loop: the gain K chosen on the linearised dynamic leg and checked on a co-simulated step."""
