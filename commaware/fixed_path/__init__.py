"""Chapter 4: communication–motion co-optimization along a fixed trajectory."""
