"""What decides a stored number: the waveguide (environment), its normal modes and the field."""
