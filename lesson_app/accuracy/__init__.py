"""`lesson-app accuracy`: every step's V against the ray-cast truth on the hard scenes (contact
gaps, grazing lights, blockers near the light, deep depth ranges, thin features, real meshes),
measured where the shadow is: the true umbra (leak), the shadow region and the lit ground."""
