"""A Foxglove JSON message checked by foxglove-sdk itself: built as the SDK's own message class
from the JSON (every field of the SDK's schema must be there, none other, each of the SDK's
type), encoded by the SDK, and decoded again with the SDK's own descriptor into JSON form, which
must give back the message."""

from __future__ import annotations

import base64
from typing import Any

import foxglove.messages as fox
from google.protobuf import message_factory
from google.protobuf.descriptor import Descriptor, EnumDescriptor, FieldDescriptor
from google.protobuf.message import Message

from services.log_export.sdk_schemas import sdk_descriptor

_TIMES = {"google.protobuf.Timestamp": "Timestamp", "google.protobuf.Duration": "Duration"}


def _sdk_class(descriptor: Descriptor) -> Any:
    name = _TIMES.get(descriptor.full_name, descriptor.name)
    return getattr(fox, name)


def _sdk_enum(enum: EnumDescriptor, value: int) -> Any:
    """The SDK's enum member for a value: its enum class is named after the message that holds
    the enum, its members after the descriptor's values in CamelCase."""
    parent = enum.containing_type.name if enum.containing_type else ""
    wanted = {v.name.replace("_", "").lower() for v in enum.values}
    for name in dir(fox):
        kind = getattr(fox, name)
        members = [m for m in dir(kind) if not m.startswith("_") and m not in ("name", "value")]
        if name.startswith(parent) and {m.lower() for m in members} == wanted:
            for member in members:
                if getattr(kind, member).value == value:
                    return getattr(kind, member)
    raise AssertionError(f"foxglove-sdk has no member {value} of {enum.full_name}")


def _build(descriptor: Descriptor, value: dict[str, Any]) -> Any:
    if descriptor.full_name in _TIMES:  # Foxglove's JSON form of times
        assert set(value) == {"sec", "nsec"}, (descriptor.full_name, value)
        return _sdk_class(descriptor)(sec=value["sec"], nsec=value["nsec"])
    names = {f.name for f in descriptor.fields}
    assert set(value) == names, (descriptor.full_name, set(value) ^ names)
    kwargs = {}
    for field in descriptor.fields:
        item = value[field.name]
        if field.is_repeated:
            assert isinstance(item, list), field.full_name
            kwargs[field.name] = [_item(field, v) for v in item]
        else:
            kwargs[field.name] = _item(field, item)
    return _sdk_class(descriptor)(**kwargs)


def _item(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        return _build(field.message_type, value)
    if field.type == FieldDescriptor.TYPE_ENUM:
        return _sdk_enum(field.enum_type, value)
    if field.type == FieldDescriptor.TYPE_BYTES:
        return base64.b64decode(value)
    return value


def _json(message: Message) -> dict[str, Any]:
    descriptor = message.DESCRIPTOR
    if descriptor.full_name in _TIMES:
        return {"sec": message.seconds, "nsec": message.nanos}
    out: dict[str, Any] = {}
    for field in descriptor.fields:
        value = getattr(message, field.name)
        if field.is_repeated:
            out[field.name] = [_json_item(field, v) for v in value]
        else:
            out[field.name] = _json_item(field, value)
    return out


def _json_item(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        return _json(value)
    if field.type == FieldDescriptor.TYPE_BYTES:
        return base64.b64encode(value).decode()
    return value


def sdk_round_trip(name: str, message: dict[str, Any]) -> dict[str, Any]:
    """The message as foxglove-sdk's class `name` holds it, encoded by the SDK and decoded with
    the SDK's descriptor, in Foxglove's JSON form (AssertionError or TypeError if the SDK's
    schema does not take it)."""
    descriptor = sdk_descriptor(name)
    encoded = _build(descriptor, message).encode()
    return _json(message_factory.GetMessageClass(descriptor).FromString(encoded))
