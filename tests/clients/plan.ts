// The TypeScript client a front end would write: types generated from the committed
// OpenAPI document (openapi-typescript, into generated/api.d.ts), calls through
// openapi-fetch, compiled under `strict` with no casts. Plans against the real server at
// BASE_URL and checks what it reads back; exits non-zero on any mismatch.
import createClient from "openapi-fetch";
import type { components, paths } from "./generated/api.js";

type Plan = components["schemas"]["PlanResponse"];
type Problem = components["schemas"]["Problem"];

const baseUrl = process.env.BASE_URL;
const token = process.env.TOKEN;
if (baseUrl === undefined || token === undefined) throw new Error("BASE_URL and TOKEN must be set");
// The JSON forms a front end reads: the plan, and problem details on errors.
const client = createClient<paths, "application/json" | "application/problem+json">({
  baseUrl,
  headers: { Authorization: `Bearer ${token}` },
});

function check(ok: boolean, what: string): void {
  if (!ok) throw new Error(`client-test (TypeScript): ${what}`);
}

const nominal = {
  uavs: [{ x_km: 40, y_km: 40 }, { x_km: 30, y_km: 30 }],
  sams: [{ x_km: 80, y_km: 80 }],
};

// A plan: every part a plan always has is there, typed.
const planned = await client.POST("/plan", { body: { scenario: "fighter-jammer", situation: nominal } });
check(planned.response.status === 200, `POST /plan answered ${planned.response.status}`);
const plan: Plan | undefined = planned.data;
if (plan === undefined) throw new Error("client-test (TypeScript): no plan");
const first = plan.decisions[0];
check(first.step === 1 && first.t_s === 0, `first decision ${JSON.stringify(first)}`);
check(first.commands.length === 2, "two commands in the first step");
check(plan.schema_version === 2, `schema_version ${plan.schema_version}`);
check(plan.outcome.status === "success", `outcome ${plan.outcome.status}`);
const last = plan.events[plan.events.length - 1];
check(last.kind === "sam_destroyed" && last.milestone, `last event ${last.kind}`);
check(last.t_s === plan.mission_time_s, "the SAM is destroyed when the mission ends");
check(plan.trajectory.length === 2 && plan.waypoints.length === 2, "a track and a route per UAV");
check(plan.search.mode === "auto", `search mode ${plan.search.mode}`);

// A re-plan from a state read off the answer, in the answer's own terms.
const k = 10;
const replanned = await client.POST("/plan", {
  body: {
    scenario: "fighter-jammer",
    search: { mode: "none" },
    state: {
      t_s: plan.decisions[k].t_s,
      uavs: plan.trajectory.map((t) => ({ position: { x_km: t.points[k].x_km, y_km: t.points[k].y_km } })),
      sams: [{ position: nominal.sams[0] }],
    },
  },
});
check(replanned.data !== undefined, `re-plan answered ${replanned.response.status}`);
check(replanned.data?.start_t_s === plan.decisions[k].t_s, "the re-plan starts at the state's time");

// A bad request: problem details, each bad field named.
const bad = await client.POST("/plan", {
  body: { scenario: "fighter-jammer", situation: { uavs: [{ x_km: 40, y_km: 40 }], sams: nominal.sams } },
});
check(bad.response.status === 422, `a wrong unit count answered ${bad.response.status}`);
const problem: Problem | undefined = bad.error;
if (problem === undefined) throw new Error("client-test (TypeScript): no problem details");
check((problem.errors ?? []).length > 0, `problem ${JSON.stringify(problem)}`);

console.log(
  `client-test (TypeScript): plan ${plan.plan_id}: ${plan.decisions.length} decisions, ` +
    `${plan.events.length} events, outcome ${plan.outcome.caption}; re-plan from t = ` +
    `${replanned.data?.start_t_s} s; 422 with ${(problem.errors ?? []).length} field error(s)`,
);
