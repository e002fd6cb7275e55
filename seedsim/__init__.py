"""seedsim: a seed-meter drawing in, seeds flowing and a seeding-uniformity report out."""

__version__ = "0.1.0"
