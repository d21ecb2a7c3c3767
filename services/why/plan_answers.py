"""The answer to "Why are you going this way?" (question=plan), in the profile's style: the
paper profile's contrast with the strongest alternative (plan_contrast), or the original
why_plan node's four lines (plan_original, the semaforr-2021 profile)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from common.records import DecisionRecord, PlanAnswer
from common.validation import RecordError
from services.why.plan_contrast import ContrastWording, contrast_answer
from services.why.plan_original import WhyPlanWording, why_plan_answer

if TYPE_CHECKING:
    from services.why.profile import WhyProfile

PlanWording = ContrastWording | WhyPlanWording
STYLES = ("contrast", "why_plan")


def parse_plan_wording(data: dict[str, Any]) -> PlanWording:
    style = data.get("style")
    if style == "contrast":
        return ContrastWording.from_toml(data)
    if style == "why_plan":
        return WhyPlanWording.from_toml(data)
    raise ValueError(f"plan.style: {style!r}; expected one of {', '.join(STYLES)}")


def plan_answer(record: DecisionRecord, profile: WhyProfile) -> tuple[PlanAnswer, dict[str, Any]]:
    """Why this route, with the numbers it was worded from. Raises RecordError naming `plan`
    for a decision that followed no plan (and, semaforr-2021, a raw cost it lacks)."""
    plan = record.plan
    if plan is None:
        raise RecordError(
            "no_plan",
            f"plan: decision {record.decision} follows no plan, so there is no route to explain",
            "plan",
        )
    if isinstance(profile.plan, ContrastWording):
        return contrast_answer(plan, profile)
    return why_plan_answer(plan, profile)
