"""The strategy as pure functions: the finger control law and state function, the grasp state
machine, the actions it computes and the messages between systems. May import ``objects``,
``robot``, ``grasp`` and ``sensing``; never a Drake system, diagram or simulator."""
