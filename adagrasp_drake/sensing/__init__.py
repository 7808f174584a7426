"""From measurements to the object's pose: contact points from joints and tactile data, pose-error
estimation per shape family. May import ``objects`` and ``robot``."""
