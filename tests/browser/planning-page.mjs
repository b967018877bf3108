// Browser test of the planning page against the real server (scripts/browser-test.sh
// starts it and sets BASE_URL): Debian's Chromium driven by playwright-core.
//   1. the page loads and shows the scenarios from GET /scenarios;
//   2. dragging a unit moves it (its coordinates change) and its rings follow;
//   3. Plan draws a track per unit and an outcome; the slider moves the units;
//   4. search "best" with uncertain positions shows what the search did and the
//      estimated success probability;
//   5. a clearance the policy's rollout does not keep shows the failure `too close`;
//   6. a UAV's QGroundControl and MAVLink files download under the server's names,
//      with the chosen firmware and altitude; a bad start time is named;
//   7. a unit dropped inside the SAM's range gets the server's error message;
//   8. a fixed-wing plan paused at the slider's time, the SAM moved, is re-planned from
//      that mission state (POST /plan with `state`) and played back from there;
//   9. a 22v10 strike package plans with every unit drawn and the allocation listed;
//  10. screenshots go to docs/screenshots/.
import { chromium } from "playwright-core";
import assert from "node:assert/strict";
import { mkdirSync, readFileSync } from "node:fs";

const base = process.env.BASE_URL;
assert.ok(base, "BASE_URL is not set");
const shots = process.env.SCREENSHOT_DIR || "docs/screenshots";
mkdirSync(shots, { recursive: true });

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
  ],
});
let failed = false;
const step = async (name, f) => {
  try {
    await f();
    console.log(`ok   ${name}`);
  } catch (e) {
    failed = true;
    console.log(`FAIL ${name}\n${e.stack || e}`);
    throw e;
  }
};

try {
  const page = await browser.newPage({ viewport: { width: 1180, height: 820 } });
  const consoleErrors = [];
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  page.on("console", (m) => m.type() === "error" && consoleErrors.push(m.text()));
  page.on("request", (r) => {
    const u = new URL(r.url());
    if (u.origin !== new URL(base).origin && u.protocol !== "blob:" && u.protocol !== "data:") {
      consoleErrors.push(`request outside the server: ${r.url()}`);
    }
  });

  await step("page loads with the served scenarios", async () => {
    await page.goto(base + "/");
    await page.waitForSelector("body[data-ready=true]", { timeout: 10000 });
    const names = await page.$$eval("#scenario option", (os) => os.map((o) => o.value));
    assert.deepEqual(names.sort(), [
      "fighter-decoy", "fighter-decoy-fixed-wing", "fighter-jammer", "fighter-jammer-fixed-wing",
      "strike", "strike-fixed-wing",
    ]);
    await page.selectOption("#scenario", "fighter-jammer");
    assert.equal(await page.locator("#units tbody tr").count(), 3);
  });

  const unitCentre = async (sel) => {
    const b = await page.locator(sel).boundingBox();
    return [b.x + b.width / 2, b.y + b.height / 2];
  };
  const inputValue = (kind, i, c) =>
    page.$eval(`#units input[data-kind=${kind}][data-index="${i}"][data-coord="${c}"]`, (e) => Number(e.value));
  const ringCentre = (id) =>
    page.$eval(`circle[data-ring="${id}"]`, (c) => [Number(c.getAttribute("cx")), Number(c.getAttribute("cy"))]);

  await step("dragging the jammer moves it and its jam ring follows", async () => {
    const before = [await inputValue("uavs", 1, 0), await inputValue("uavs", 1, 1)];
    assert.deepEqual(before, [30, 30]);
    const ringBefore = await ringCentre("uav1_jam_range");
    const [x, y] = await unitCentre('.unit[data-uav="1"] circle');
    await page.mouse.move(x, y);
    await page.mouse.down();
    await page.mouse.move(x - 20, y + 15, { steps: 6 });
    await page.mouse.move(x - 30, y + 25, { steps: 6 });
    await page.mouse.up();
    const after = [await inputValue("uavs", 1, 0), await inputValue("uavs", 1, 1)];
    assert.ok(after[0] < before[0] - 2 && after[1] < before[1] - 2, `jammer at ${after}`);
    const ringAfter = await ringCentre("uav1_jam_range");
    assert.ok(ringAfter[0] < ringBefore[0] - 20 && ringAfter[1] > ringBefore[1] + 15, `ring at ${ringAfter}`);
  });

  await step("Plan draws the tracks and the outcome", async () => {
    await page.click("#plan");
    await page.waitForSelector("#outcome[data-status]", { timeout: 15000 });
    const status = await page.$eval("#outcome", (e) => e.dataset.status);
    assert.equal(status, "success", await page.textContent("#outcome"));
    const tracks = await page.$$eval("polyline.track", (ps) => ps.map((p) => p.getAttribute("points").split(" ").length));
    assert.equal(tracks.length, 2);
    for (const n of tracks) assert.ok(n > 5, `track of ${n} points`);
    const kinds = await page.$$eval("#events li", (ls) => ls.map((l) => l.dataset.kind));
    assert.ok(kinds.includes("jamming_on") && kinds.includes("sam_destroyed"), kinds.join(","));
    assert.ok(await page.isHidden("#error"));
  });

  await step("the time slider moves the units", async () => {
    const marker = () => page.$eval('.marker[data-uav="0"]', (m) => [m.dataset.xKm, m.dataset.yKm].map(Number));
    const slider = page.locator("#slider");
    const max = Number(await slider.getAttribute("max"));
    assert.ok(max > 10, `slider max ${max}`);
    await slider.fill("0");
    const start = await marker();
    assert.deepEqual(start, [40, 40]);
    await slider.fill(String(Math.floor(max / 2)));
    const mid = await marker();
    await slider.fill(String(max));
    const end = await marker();
    assert.ok(Math.hypot(mid[0] - start[0], mid[1] - start[1]) > 5, `mid ${mid}`);
    assert.ok(Math.hypot(end[0] - mid[0], end[1] - mid[1]) > 5, `end ${end}`);
    assert.equal(await page.$eval(".sam", (g) => g.dataset.destroyed), "true");
    assert.match(await page.textContent("#time"), /t = \d+ s/);
    await page.screenshot({ path: `${shots}/planning-page.png` });
  });

  await step("search best with uncertain positions shows the search and the success probability", async () => {
    await page.selectOption("#search-mode", "best");
    await page.click("details:has(#uncertain) summary");
    await page.check("#uncertain");
    await page.fill("#samples", "32");
    await page.click("#plan");
    await page.waitForSelector('#search-info[data-searched="true"]', { timeout: 20000 });
    const info = await page.textContent("#search-info");
    assert.match(info, /Search best: \d+ candidates in \d+ iterations/, info);
    assert.match(info, /flying the plan as returned/, info);
    const p = Number(await page.$eval("#search-info", (e) => e.dataset.probability));
    assert.ok(p >= 0 && p <= 1, `probability ${p}`);
    await page.screenshot({ path: `${shots}/planning-page-search.png` });
    // Back to the default (and the layout) for the steps below.
    await page.selectOption("#search-mode", "auto");
    await page.uncheck("#uncertain");
    await page.click("details:has(#uncertain) summary");
    // The playback markers sit on the starts at t = 0: move them off for the drag below.
    const slider = page.locator("#slider");
    await slider.fill(await slider.getAttribute("max"));
  });

  await step("a clearance the policy's rollout does not keep is a failure: too close", async () => {
    await page.fill("#clearance", "10");
    await page.selectOption("#search-mode", "none");
    await page.click("#plan");
    await page.waitForSelector('#outcome[data-status="failure"]', { timeout: 15000 });
    assert.match(await page.textContent("#outcome"), /too close/);
    await page.fill("#clearance", "0");
    await page.selectOption("#search-mode", "auto");
    await page.click("#plan");
    await page.waitForSelector('#outcome[data-status="success"]', { timeout: 15000 });
    // The markers off the starts again, for the drag below.
    const slider = page.locator("#slider");
    await slider.fill(await slider.getAttribute("max"));
  });

  await step("a UAV's ground-station files download with the server's names", async () => {
    await page.click("details:has(#start-time) summary");
    await page.fill("#start-time", "2026-12-14T09:30:00Z");
    await page.fill("#altitude", "1200");
    await page.selectOption("#firmware", "ardupilot");
    await page.selectOption("#ground-uav", "jammer");
    const [qgc] = await Promise.all([page.waitForEvent("download"), page.click("#download-qgc")]);
    assert.match(qgc.suggestedFilename(), /^sead-[0-9a-f]+-uav1-jammer\.plan$/);
    const plan = JSON.parse(readFileSync(await qgc.path(), "utf8"));
    assert.equal(plan.fileType, "Plan");
    assert.equal(plan.mission.firmwareType, 3);
    // The paper's fighter-jammer has no flight limits: its files are for a multirotor.
    assert.equal(plan.mission.vehicleType, 2);
    const wps = plan.mission.items.filter((i) => i.command === 16);
    assert.ok(wps.length > 0 && wps.every((i) => i.frame === 3 && i.params[6] === 1200), JSON.stringify(wps[0]));
    const [wpl] = await Promise.all([page.waitForEvent("download"), page.click("#download-wpl")]);
    assert.match(wpl.suggestedFilename(), /-uav1-jammer\.waypoints$/);
    const lines = readFileSync(await wpl.path(), "utf8").trim().split("\n");
    assert.equal(lines[0], "QGC WPL 110");
    assert.equal(lines.length, plan.mission.items.length + 2, "header, home and the same items");
    // A bad start time is named by the server.
    await page.fill("#start-time", "tomorrow");
    await page.click("#download-qgc");
    await page.waitForSelector("#error:not([hidden])", { timeout: 10000 });
    assert.match(await page.textContent("#error"), /start_time/);
    await page.fill("#start-time", "");
    await page.click("details:has(#start-time) summary");
  });

  await step("a unit dropped inside the SAM's range shows the server's error", async () => {
    const [sx, sy] = await unitCentre(".sam polygon");
    const [x, y] = await unitCentre('.unit[data-uav="0"] circle');
    await page.mouse.move(x, y);
    await page.mouse.down();
    await page.mouse.move(sx - 40, sy + 40, { steps: 10 });
    await page.mouse.up();
    assert.equal(await page.locator("polyline.track").count(), 0, "moving a unit clears the plan");
    await page.click("#plan");
    await page.waitForSelector("#error:not([hidden])", { timeout: 10000 });
    const text = await page.textContent("#error");
    assert.match(text, /HTTP 422/);
    assert.match(text, /situation\.uavs\[0\]/);
    assert.match(text, /inside its 40 km range/);
    await page.screenshot({ path: `${shots}/planning-page-error.png` });
  });

  await step("pause a fixed-wing plan, move the SAM, re-plan the rest from there", async () => {
    await page.selectOption("#scenario", "fighter-decoy-fixed-wing");
    await page.click("#plan");
    await page.waitForSelector("#outcome[data-status]", { timeout: 15000 });
    assert.equal(await page.$eval("#outcome", (e) => e.dataset.status), "success", await page.textContent("#outcome"));
    const slider = page.locator("#slider");
    await slider.fill("12");
    const marker = () => page.$eval('.marker[data-uav="0"]', (m) => [m.dataset.xKm, m.dataset.yKm].map(Number));
    const at12 = await marker();
    await page.click("#pause-edit");
    assert.equal(await page.$eval("#replan-info", (e) => e.dataset.tS), "48");
    assert.match(await page.textContent("#plan"), /Re-plan from t = 48 s/);
    // The fighter's start handle is now where the plan had it at t = 48 s.
    const x0 = await inputValue("uavs", 0, 0);
    const y0 = await inputValue("uavs", 0, 1);
    assert.ok(Math.abs(x0 - at12[0]) < 0.01 && Math.abs(y0 - at12[1]) < 0.01, `${x0},${y0} vs ${at12}`);
    // The SAM turns out to be 15 km further west.
    const samX = await inputValue("sams", 0, 0);
    await page.fill('#units input[data-kind=sams][data-index="0"][data-coord="0"]', String(samX - 15));
    await page.press('#units input[data-kind=sams][data-index="0"][data-coord="0"]', "Tab");
    const [req] = await Promise.all([page.waitForRequest((r) => r.url().endsWith("/plan") && r.method() === "POST"), page.click("#plan")]);
    const body = JSON.parse(req.postData());
    assert.equal(body.situation, undefined);
    assert.equal(body.state.t_s, 48);
    assert.ok(Math.abs(body.state.sams[0].position.x_km - (samX - 15)) < 1e-9, JSON.stringify(body.state.sams[0]));
    assert.ok(Number.isFinite(body.state.uavs[0].heading_math_rad) && body.state.uavs[0].speed_mps >= 80, JSON.stringify(body.state.uavs[0]));
    await page.waitForSelector('#outcome[data-start-t-s="48"]', { timeout: 15000 });
    assert.equal(await page.$eval("#outcome", (e) => e.dataset.status), "success", await page.textContent("#outcome"));
    assert.match(await page.textContent("#outcome"), /re-planned from t = 48 s/);
    assert.equal(await slider.getAttribute("min"), "12");
    await slider.fill("12");
    const again = await marker();
    assert.ok(Math.hypot(again[0] - at12[0], again[1] - at12[1]) < 0.01, `${again} vs ${at12}`);
    await slider.fill(await slider.getAttribute("max"));
    assert.equal(await page.$eval(".sam", (g) => g.dataset.destroyed), "true");
    await page.screenshot({ path: `${shots}/planning-page-replan.png` });
  });

  await step("a 22v10 strike package on a 300 km map: every unit planned, the allocation listed", async () => {
    await page.selectOption("#scenario", "strike");
    assert.equal(await page.isVisible("#package"), true);
    assert.match(await page.textContent("#package-limits"), /1–10 fighters, 0–4 jammers, 0–8 decoys against 1–10 SAMs/);
    await page.selectOption("#preset", "10,4,8,10,300");
    // The policy's own rollout: what the page draws is under test here, not how long a
    // search takes (the plan-time benchmark reports that).
    await page.selectOption("#search-mode", "none");
    assert.equal(await page.locator("#units tbody tr").count(), 32);
    assert.equal(await page.inputValue("#map-size"), "300");
    const [req] = await Promise.all([
      page.waitForRequest((r) => r.url().endsWith("/plan") && r.method() === "POST"),
      page.click("#plan"),
    ]);
    const body = JSON.parse(req.postData());
    assert.equal(body.situation.uavs.length, 22);
    assert.equal(body.situation.sams.length, 10);
    assert.equal(body.situation.map_size_km, 300);
    assert.deepEqual([...new Set(body.situation.uavs.map((u) => u.role))], ["fighter", "jammer", "decoy"]);
    await page.waitForSelector("#outcome[data-status]", { timeout: 60000 });
    assert.equal(await page.locator("#tracks polyline.track").count(), 22);
    assert.equal(await page.locator(".sam").count(), 10);
    assert.equal(await page.isVisible("#allocation"), true);
    // Every strike listed names a fighter, and is a sam_destroyed event of the plan.
    const strikes = await page.$$eval("#strikes li[data-sam]", (ls) => ls.map((l) => [l.dataset.sam, l.dataset.uav, l.textContent]));
    const destroyed = await page.$$eval('#events li[data-kind="sam_destroyed"]', (ls) => ls.length);
    assert.equal(strikes.length, destroyed);
    for (const [, , text] of strikes) assert.match(text, /^SAM \d+ ← fighter \d+ at t = \d+/);
    assert.match(await page.textContent("#legend"), /fighters.*jammers.*decoys/);
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: `${shots}/planning-page-strike.png` });
    // Units come and go: a SAM removed, a decoy added.
    await page.click('#units button.remove[title="remove SAM 9"]');
    await page.click('[data-add="decoy"]');
    assert.equal(await page.locator("#units tbody tr").count(), 32);
    assert.equal(await page.locator(".sam").count(), 9);
  });

  await step("no script errors and nothing fetched from outside the server", async () => {
    assert.deepEqual(consoleErrors.filter((e) => !/status of 422/.test(e)), []);
  });
} finally {
  await browser.close();
}
process.exit(failed ? 1 : 0);
