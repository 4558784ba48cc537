"""A synthetic, physically consistent triple jump of the paper's subject (labelled synthetic everywhere)."""
