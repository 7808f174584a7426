"""Typed configurations as plain data: dataclasses and Drake's config structs (``__fields__``,
as ``MultibodyPlantConfig`` and ``SimulatorConfig``) as the dicts, lists and numbers that JSON
stores and ``yaml_load_typed`` reads back, and compared by that data (Drake's structs define no
equality of their own)."""

from dataclasses import fields, is_dataclass


def config_fields(kind) -> dict | None:
    """{field name: type} of a dataclass or a Drake config struct; None for any other type."""
    if is_dataclass(kind):
        return {f.name: f.type for f in fields(kind)}
    if isinstance(kind, type) and hasattr(kind, "__fields__"):
        return {f.name: f.type for f in kind.__fields__}
    return None


def plain_data(config):
    """``config`` (a dataclass, a Drake config struct, or nested lists of them) as plain dicts,
    lists and numbers."""
    schema = config_fields(type(config))
    if schema is not None:
        return {name: plain_data(getattr(config, name)) for name in schema}
    if isinstance(config, (list, tuple)):
        return [plain_data(item) for item in config]
    return config


class EqualByData:
    """A dataclass mix-in (with ``eq=False``): equal when of one type with the same
    :func:`plain_data`, which compares the Drake structs it holds field by field."""

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return plain_data(self) == plain_data(other)

    __hash__ = None
