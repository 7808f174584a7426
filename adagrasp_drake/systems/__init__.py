"""The grasp diagram's Drake LeafSystems, one per file, each thin over the pure functions of the
layers below: ports and state declared in ``__init__``, Calc methods and update events that call
``control``, ``sensing``, ``grasp``, ``robot`` and ``objects``. May import those; never ``sim`` or
``campaign``."""
