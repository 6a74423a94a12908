"""pichs-drake: physics-informed corridor search for contact-rich collaborative path clearing."""
__version__ = "0.1.0"
