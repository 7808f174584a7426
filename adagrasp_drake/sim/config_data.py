"""Typed configurations as plain data: dataclasses and Drake's config structs (``__fields__``,
as ``MultibodyPlantConfig`` and ``SimulatorConfig``) as the dicts, lists and numbers that JSON
stores and ``yaml_load_typed`` reads back, and compared and pickled by that data (Drake's structs
define no equality of their own and do not pickle)."""

from dataclasses import fields, is_dataclass

import yaml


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


def from_plain_data(kind, data):
    """The ``kind`` (a dataclass schema) of :func:`plain_data` ``data``, through
    ``yaml_load_typed`` (no validation beyond its types)."""
    from pydrake.common.yaml import yaml_load_typed

    return yaml_load_typed(schema=kind, data=yaml.safe_dump(data))


class ByPlainData:
    """A dataclass mix-in (with ``eq=False``) for a configuration holding Drake structs: equal
    when of one type with the same :func:`plain_data` (field by field, where Drake's structs
    compare by identity), and pickled as that data (Drake's structs do not pickle), so that the
    configuration travels to another process, a Dask worker say."""

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return plain_data(self) == plain_data(other)

    __hash__ = None

    def __reduce__(self):
        return from_plain_data, (type(self), plain_data(self))
