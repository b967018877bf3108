"""The Python client a front end or a notebook would use: generated from the committed
OpenAPI document by openapi-python-client (into the folder given as the first argument,
as the package `sead_client`), planning against the real server at BASE_URL with the
bearer token TOKEN. Exits non-zero on any mismatch."""
import os
import sys

sys.path.insert(0, sys.argv[1])

from sead_client import AuthenticatedClient  # noqa: E402
from sead_client.api.planning import post_plan  # noqa: E402
from sead_client.models import PlanRequest, PlanResponse, Problem  # noqa: E402


def check(ok, what):
    if not ok:
        sys.exit(f"client-test (Python): {what}")


client = AuthenticatedClient(base_url=os.environ["BASE_URL"], token=os.environ["TOKEN"])
nominal = {"uavs": [{"x_km": 40, "y_km": 40}, {"x_km": 30, "y_km": 30}], "sams": [{"x_km": 80, "y_km": 80}]}

with client as c:
    answer = post_plan.sync_detailed(
        client=c, body=PlanRequest.from_dict({"scenario": "fighter-decoy", "situation": nominal})
    )
    check(answer.status_code == 200, f"POST /plan answered {answer.status_code}")
    plan = answer.parsed
    check(isinstance(plan, PlanResponse), f"parsed {type(plan).__name__}, not PlanResponse")
    check(plan.schema_version == 2, f"schema_version {plan.schema_version}")
    check(plan.decisions[0].step == 1 and plan.decisions[0].t_s == 0.0, "the first decision")
    check(plan.outcome.status == "success", f"outcome {plan.outcome.status}")
    check(plan.events[-1].kind == "sam_destroyed", f"last event {plan.events[-1].kind}")
    check(plan.events[-1].t_s == plan.mission_time_s, "the SAM is destroyed when the mission ends")
    check(len(plan.trajectory) == 2 and len(plan.waypoints) == 2, "a track and a route per UAV")

    bad = post_plan.sync_detailed(
        client=c,
        body=PlanRequest.from_dict({"scenario": "fighter-decoy", "situation": nominal, "max_steps": 0}),
    )
    check(bad.status_code == 422, f"max_steps 0 answered {bad.status_code}")
    check(isinstance(bad.parsed, Problem), f"parsed {type(bad.parsed).__name__}, not Problem")
    fields = [e.field for e in bad.parsed.errors]
    check(fields == ["max_steps"], f"fields {fields}")

unauth = AuthenticatedClient(base_url=os.environ["BASE_URL"], token="not-the-token")
with unauth as c:
    refused = post_plan.sync_detailed(
        client=c, body=PlanRequest.from_dict({"scenario": "fighter-decoy", "situation": nominal})
    )
    check(refused.status_code == 401 and isinstance(refused.parsed, Problem), "a wrong token")

print(f"client-test (Python): plan {plan.plan_id}: {len(plan.decisions)} decisions, "
      f"{len(plan.events)} events, outcome {plan.outcome.caption}; 422 naming {fields}; 401 for a wrong token")
