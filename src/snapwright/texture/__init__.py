"""Textures from the photos (thesis 6.6.2): best view per texel, brushing, Poisson blending,
shadow compensation and atlas packing; pure algorithms over arrays, driven by the model's ops."""
