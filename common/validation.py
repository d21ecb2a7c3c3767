"""Decoding and checking DecisionRecords, with errors that name the offending field.

A record is checked against the action table of the profile that will explain it,
because "forward:6" is an action in one profile and not in another.
"""

from __future__ import annotations

import json
import math
from typing import Any

import msgspec

from common.actions import PAUSE, ActionNameError, ActionTable
from common.records import VETOERS, DecisionRecord, ErrorReply, normalize_tier

_json_decoder = msgspec.json.Decoder(DecisionRecord)
_msgpack_decoder = msgspec.msgpack.Decoder(DecisionRecord)


class RecordError(ValueError):
    """A request or record that cannot be served; `code` is stable, `field` names the culprit."""

    def __init__(self, code: str, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.code = code
        self.field = field

    @property
    def message(self) -> str:
        return str(self)

    def reply(self) -> ErrorReply:
        return ErrorReply(error=self.code, message=self.message, field=self.field)


def _field_of(error: msgspec.ValidationError) -> str | None:
    """The `$.a.b` path msgspec puts at the end of its messages, as `a.b`."""
    text = str(error)
    marker = " - at `$"
    if marker not in text:
        return None
    path = text.rsplit(marker, 1)[1].rstrip("`")
    return path.lstrip(".") or None


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _mapping_culprit(obj: Any, top: str) -> str | None:
    """msgspec writes dict keys as `[...]`; find the key whose value has the wrong type."""
    if not isinstance(obj, dict) or not isinstance(obj.get(top), dict):
        return None
    for key, value in obj[top].items():
        if top == "comments":
            if not isinstance(value, dict):
                return f"comments.{key}"
            for action, strength in value.items():
                if not _is_number(strength):
                    return f"comments.{key}.{action}"
        elif top == "vetoes" and not isinstance(value, str):
            return f"vetoes.{key}"
        elif top == "timings" and not _is_number(value):
            return f"timings.{key}"
    return None


def _invalid(error: msgspec.ValidationError, obj: Any) -> RecordError:
    field = _field_of(error)
    if field is not None and "[...]" in field:
        field = _mapping_culprit(obj, field.split("[", 1)[0]) or field
    message = str(error).rsplit(" - at `$", 1)[0]
    where = f"{field}: " if field else ""
    return RecordError("invalid_record", f"{where}invalid decision record: {message}", field)


def convert_record(obj: Any) -> DecisionRecord:
    """Turn decoded JSON (builtins) into a DecisionRecord, or raise RecordError."""
    try:
        return msgspec.convert(obj, DecisionRecord)
    except msgspec.ValidationError as e:
        raise _invalid(e, obj) from None


def decode_record_json(data: bytes | str) -> DecisionRecord:
    """Decode the JSON form. NaN and Infinity (not JSON, but what Python writes) are read
    so that the strength check can name the field instead of calling the line malformed."""
    try:
        return _json_decoder.decode(data)
    except msgspec.ValidationError as e:
        raise _invalid(e, msgspec.json.decode(data)) from None
    except msgspec.DecodeError as e:
        try:
            obj = json.loads(data)
        except (ValueError, UnicodeDecodeError):
            raise RecordError("malformed_json", f"malformed JSON: {e}") from None
        if not isinstance(obj, dict):
            raise RecordError("invalid_record", "a decision record must be a JSON object") from None
        return convert_record(obj)


def decode_record_msgpack(data: bytes) -> DecisionRecord:
    try:
        return _msgpack_decoder.decode(data)
    except msgspec.ValidationError as e:
        raise _invalid(e, msgspec.msgpack.decode(data)) from None
    except msgspec.DecodeError as e:
        raise RecordError("malformed_msgpack", f"malformed MessagePack: {e}") from None


def _check_action(name: str, table: ActionTable, field: str) -> None:
    if name in table.name_set:
        return
    try:
        table.require(name)
    except ActionNameError as e:
        raise RecordError("unknown_action", f"{field}: {e}", field) from None


def validate_record(record: DecisionRecord, table: ActionTable) -> str:
    """Check a record's meaning against an action table; return its normalised tier.

    `candidates` are the actions tier 3 weighed; vetoed actions may be listed there too
    or only in `vetoes` (as interfaces.md does). Raises RecordError naming the field for:
    an unknown tier or action, a chosen action that is not a candidate or was vetoed, a
    strength that is not finite or outside [0, 10], a comment on a vetoed or non-candidate
    action, an unknown vetoer, and a tier-3 record without comments (unless tier 1 left
    only the pause).
    """
    tier = normalize_tier(record.tier)
    if tier is None:
        raise RecordError(
            "unknown_tier",
            f"tier: {record.tier!r} is not a tier; expected 'victory', 'enforcer', 'tier3' "
            "or an original code 1.1 ... 1.8",
            "tier",
        )
    candidates = record.candidates
    if not candidates:
        raise RecordError("empty_candidates", "candidates: the list is empty", "candidates")
    seen: set[str] = set()
    for i, name in enumerate(candidates):
        _check_action(name, table, f"candidates[{i}]")
        if name in seen:
            raise RecordError(
                "duplicate_candidate", f"candidates[{i}]: {name!r} is listed twice", "candidates"
            )
        seen.add(name)
    _check_action(record.chosen, table, "chosen")
    if record.chosen not in seen:
        raise RecordError(
            "chosen_not_candidate",
            f"chosen: {record.chosen!r} is not among the candidates",
            "chosen",
        )
    for name, vetoer in record.vetoes.items():
        field = f"vetoes.{name}"
        _check_action(name, table, field)
        if vetoer not in VETOERS:
            raise RecordError(
                "unknown_vetoer",
                f"{field}: {vetoer!r} is not a vetoing advisor; expected one of "
                + ", ".join(VETOERS),
                field,
            )
    if record.chosen in record.vetoes:
        raise RecordError(
            "chosen_vetoed",
            f"chosen: {record.chosen!r} was vetoed by {record.vetoes[record.chosen]}",
            "chosen",
        )
    for advisor, row in record.comments.items():
        if not advisor:
            raise RecordError("invalid_record", "comments: an advisor name is empty", "comments")
        for name, strength in row.items():
            if name in seen and 0.0 <= strength <= 10.0 and name not in record.vetoes:
                continue  # the common case, checked without building messages
            field = f"comments.{advisor}.{name}"
            _check_action(name, table, field)
            if name in record.vetoes:
                raise RecordError(
                    "comment_on_vetoed",
                    f"{field}: {name!r} was vetoed by {record.vetoes[name]}, "
                    "so no advisor may comment on it",
                    field,
                )
            if name not in seen:
                raise RecordError(
                    "comment_not_candidate", f"{field}: {name!r} is not a candidate", field
                )
            if not math.isfinite(strength) or not 0.0 <= strength <= 10.0:
                raise RecordError(
                    "bad_strength",
                    f"{field}: strength {strength!r} is not a finite number in [0, 10]",
                    field,
                )
    if tier == "tier3":
        if not any(record.comments.values()):
            if not only_pause_left(record):
                raise RecordError(
                    "empty_comments",
                    "comments: a tier-3 record needs advisor comments",
                    "comments",
                )
        elif not any(record.chosen in row for row in record.comments.values()):
            raise RecordError(
                "chosen_uncommented",
                f"chosen: no advisor commented on {record.chosen!r} in a tier-3 record",
                "chosen",
            )
    return tier


def only_pause_left(record: DecisionRecord) -> bool:
    """Tier 1 vetoed every action but the pause, and the pause was taken."""
    return (
        record.chosen == PAUSE
        and bool(record.vetoes)
        and all(name == PAUSE or name in record.vetoes for name in record.candidates)
    )


def offered_actions(record: DecisionRecord) -> list[str]:
    """The decision's whole action set: the candidates tier 3 weighed and the vetoed ones."""
    return [*record.candidates, *(name for name in record.vetoes if name not in record.candidates)]
