"""The role table (roles.toml) and the access control made from it."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest
import zenoh

from common.keys import SERVICES, key_table
from services.ops.roles import (
    FLOWS,
    KINDS,
    RoleError,
    access_control,
    load_roles,
    parse_roles,
    role_table,
)


def test_the_shipped_table_grants_each_role_what_it_needs_and_no_more() -> None:
    roles = load_roles()
    assert list(roles) == [
        "sim",
        "controller",
        "spatial_model",
        "why",
        "dashboard",
        "companion",
        "ops",
    ]
    companion = {kind: keys for kind, keys in roles["companion"].rights.items() if keys}
    assert companion == {"query": ("why/explain",), "sub": ("why/explanation", "controller/task")}
    assert {kind: keys for kind, keys in roles["ops"].rights.items() if keys} == {
        "liveliness": ("alive/*",),
        "query": ("*/info",),
    }
    assert roles["sim"].rights["queryable"] == (
        "sim/act",
        "sim/reset",
        "sim/world",
        "sim/state",
        "sim/scan",
        "sim/people",
        "sim/people_truth",
        "sim/info",
    )
    for role in roles.values():
        assert role.about
        assert role.rights["token"] in ((), (f"alive/{role.name}",)), role.name
        every_key = [key for keys in role.rights.values() for key in keys]
        assert "**" not in " ".join(every_key), role.name
        served = role.rights["queryable"]
        own_info = served == (f"{role.name}/info",)  # the live view serves its info only
        assert (
            served == () or own_info or role.name in ("sim", "controller", "spatial_model", "why")
        )


def test_every_key_of_the_key_table_is_served_by_its_service() -> None:
    """common/data/keys.toml says who serves and publishes what; the owner has the right."""
    roles = load_roles()
    for row in key_table():
        owners = SERVICES if row.service == "every service" else (row.service,)
        for owner in owners:
            key = row.key.replace("<service>", owner)
            kind = {"publisher": "pub", "queryable": "queryable", "liveliness": "token"}[row.kind]
            assert key in roles[owner].rights[kind], (owner, kind, key)


def test_only_the_sim_answers_actions_and_resets() -> None:
    for role in load_roles().values():
        queryable = role.rights["queryable"]
        assert ("sim/act" in queryable) == (role.name == "sim")
        assert ("sim/reset" in queryable) == (role.name == "sim")
        can_drive = any(key in ("sim/act", "sim/*") for key in role.rights["query"])
        assert can_drive == (role.name == "controller"), role.name


def test_only_the_controller_publishes_decisions() -> None:
    for role in load_roles().values():
        assert ("controller/decision" in role.rights["pub"]) == (role.name == "controller")


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({}, "no roles"),
        ({"Sim": {"about": "x"}}, "role 'Sim': a role name"),
        ({"router": {"about": "x"}}, "role 'router'"),
        ({"sim": "x"}, "must be a table"),
        ({"sim": {"about": "x", "publish": ["a"]}}, "unknown field 'publish'"),
        ({"sim": {"pub": ["a"]}}, "field 'about'"),
        ({"sim": {"about": "x", "pub": "a"}}, "field 'pub' must be a list"),
        ({"sim": {"about": "x", "pub": ["/sim/state"]}}, "key '/sim/state' must be relative"),
        ({"sim": {"about": "x", "sub": ["sim/$*"]}}, "chunk '$*'"),
        ({"sim": {"about": "x", "query": ["sim//act"]}}, "chunk ''"),
    ],
)
def test_a_bad_table_is_refused_naming_the_role_and_field(table: Any, message: str) -> None:
    with pytest.raises(RoleError, match=re.escape(message)):
        parse_roles(table, "t.toml")


def test_an_unreadable_table_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(RoleError, match="cannot read"):
        load_roles(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[sim\n")
    with pytest.raises(RoleError, match=r"bad\.toml: not valid TOML"):
        load_roles(tmp_path / "bad.toml")


def test_the_access_control_denies_by_default_and_binds_each_subject_three_ways() -> None:
    acl = access_control(load_roles(), ["freight", "other"])
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    for subject in acl["subjects"]:
        role = subject["id"]
        assert subject == {
            "id": role,
            "cert_common_names": [role],
            "usernames": [role],
            "link_protocols": ["tls"],
        }
    rules = {rule["id"]: rule for rule in acl["rules"]}
    assert all(rule["permission"] == "allow" for rule in rules.values())
    in_policies = [rule for policy in acl["policies"] for rule in policy["rules"]]
    assert sorted(in_policies) == sorted(rules)  # each rule in exactly one policy
    for policy in acl["policies"]:
        assert policy["subjects"] == [policy["id"]]
        assert all(rule.startswith(policy["id"] + ":") for rule in policy["rules"])
    act = rules["controller:query:ingress"]
    assert act["flows"] == ["ingress"] and act["messages"] == ["query"]
    assert "whynav/freight/sim/*" in act["key_exprs"] and "whynav/other/sim/*" in act["key_exprs"]
    assert rules["controller:query:egress"]["messages"] == ["reply", "declare_queryable"]
    assert rules["controller:pub:egress"]["messages"] == ["declare_subscriber"]
    assert not any(rule.startswith("companion:pub") for rule in rules)
    assert [p["id"] for p in acl["policies"]] == [s["id"] for s in acl["subjects"]]


def test_every_kind_becomes_its_messages_in_both_directions() -> None:
    table = {"all": {"about": "x", **{kind: ["k"] for kind in KINDS}}}
    rules = access_control(parse_roles(table), ["r"])["rules"]
    made = {(rule["id"], tuple(rule["messages"])) for rule in rules}
    expected = {
        (f"all:{kind}:{flow}", messages) for kind in KINDS for flow, messages in FLOWS[kind]
    }
    assert made == expected
    assert all(rule["key_exprs"] == ["whynav/r/k"] for rule in rules)


def test_a_role_without_rights_has_a_subject_but_no_policy() -> None:
    acl = access_control(parse_roles({"nobody": {"about": "x"}}), ["r"])
    assert [s["id"] for s in acl["subjects"]] == ["nobody"] and acl["policies"] == []


def test_robots_are_checked() -> None:
    with pytest.raises(RoleError, match="at least one robot"):
        access_control(load_roles(), [])
    with pytest.raises(ValueError, match="robot name 'a/b'"):
        access_control(load_roles(), ["a/b"])


def test_zenoh_accepts_the_access_control() -> None:
    conf = zenoh.Config()
    conf.insert_json5("access_control", json.dumps(access_control(load_roles(), ["freight"])))
    assert json.loads(conf.get_json("access_control/default_permission")) == "deny"


def test_the_security_docs_show_the_role_table_as_the_toml_grants_it() -> None:
    """docs/security.md once left out controller/occupancy, which roles.toml grants."""
    docs = (Path(__file__).resolve().parents[2] / "docs" / "security.md").read_text()
    table = role_table(load_roles())
    assert table in docs, f"docs/security.md's role table is out of date; it should read:\n{table}"
