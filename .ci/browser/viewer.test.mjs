// Browser test of the viewer at `/` against a running server (URL in $BASE_URL):
// open the page, load the three-UAV sequential example, plan it, wait for the
// tracks, and assert on the page state, the time slider, the separation figure and
// the flight table (fleet-checks.mjs); save a screenshot ($SCREENSHOT); then
// check the downloads, colours and fused layer, drag and click on the map, clear
// the results by loading an example and be told of a rejected field
// (planning-checks.mjs); upload a DEM with its position on Earth. Then: open the job rewritten with a
// holding pattern and resolution steps and check they are drawn and flown; the job with markup in its
// UAV ids (the job's JSON rewritten on its way to the page, whatever the server
// accepts) and check it shows as text and runs nothing; open /docs under its
// content security policy; upload a large DEM with its progress, cancel one and be
// told of a refused one, and follow a job whose event stream breaks
// (feedback-checks.mjs); and, when $KEYED_URL names a server started with
// --api-key $API_KEY, enter the key in the viewer and plan through it; when
// $BASEMAP_BASE_URL names a server started with --basemap-mbtiles, the basemap
// (basemap-checks.mjs).
// A job on a 6.35 M-cell terrain, the compression and the cold load: large-checks.mjs.
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { basemapChecks } from "./basemap-checks.mjs";
import { reconnectChecks, uploadChecks } from "./feedback-checks.mjs";
import { holdingChecks, separationChecks, sliderChecks, tableChecks, withHolding } from "./fleet-checks.mjs";
import { largeChecks } from "./large-checks.mjs";
import { clearingChecks, downloadChecks, editChecks, failedJobChecks, infeasibleChecks, layoutChecks, terrainChangeChecks }
  from "./planning-checks.mjs";
import { firstMinuteChecks } from "./first-minute-checks.mjs";

const base = process.env.BASE_URL || "http://127.0.0.1:8080";
const shot = process.env.SCREENSHOT || "viewer.png";
const keyedBase = process.env.KEYED_URL;
const apiKey = process.env.API_KEY;
const basemapBase = process.env.BASEMAP_BASE_URL;
const HOSTILE = '<img src=x onerror="window.__xss=1">';
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
let failures = 0;
let passes = 0;
const check = (ok, what) => {
  console.log(`${ok ? "ok" : "FAILED"} - ${what}`);
  if (ok) passes++; else failures++;
};
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  const consoleErrors = [];
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  const elsewhere = [];
  page.on("request", (r) => { if (new URL(r.url()).origin !== new URL(base).origin) elsewhere.push(r.url()); });
  await page.goto(base + "/", { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#terrain-select option").length > 0, null, { timeout: 20000 });
  check(await page.locator("#terrain-select").inputValue() === "demo", "the demo terrain is selected");
  await page.waitForSelector("#map .main-svg", { timeout: 20000 });
  await page.selectOption("#example-select", "paper-3uav-sequential");
  await page.waitForFunction(() => document.getElementById("mission-json").value.includes("uav-3"), null, { timeout: 10000 });
  await page.click("#submit");
  await page.waitForFunction(() => document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 60000 });
  const stateLabel = await page.locator("#coordination-state").textContent();
  check(stateLabel === "sequential", `coordination state label is "sequential" (got "${stateLabel}")`);
  const tracks = await page.locator("#map").getAttribute("data-track-count");
  check(tracks === "3", `three tracks drawn (got ${tracks})`);
  const drawn = await page.evaluate(() => document.getElementById("map").data.filter((t) => t.meta === "track").length);
  check(drawn === 3, `the map holds three track traces (got ${drawn})`);
  check(await page.locator("#constraint-table tr").count() > 3, "the constraint report is shown");
  check(await page.locator("#cost-table tr").count() === 4, "the cost table has one row per UAV");
  check((await page.locator("#progress").evaluate((p) => p.value)) === 1, "the progress bar is full");
  check(/job=/.test(page.url()), "the URL links the job");
  const jobId = new URL(page.url()).searchParams.get("job");
  const result = (await (await fetch(`${base}/v1/jobs/${encodeURIComponent(jobId)}`)).json()).result;
  await tableChecks(page, check, result);
  await separationChecks(page, check, result);
  await sliderChecks(page, check, result);
  await page.locator("#time-slider").fill(String(0.4 * Number(await page.locator("#time-slider").getAttribute("max"))));
  await page.screenshot({ path: shot, fullPage: true });
  await downloadChecks(page, check, base, jobId, result);
  await editChecks(page, check);
  await clearingChecks(page, check, jobId);
  // Upload a projected DEM with its position on Earth.
  await page.click("#upload-position summary");
  await page.fill("#upload-lat", "36.68038");
  await page.fill("#upload-lon", "-88.11921");
  const dem = fileURLToPath(new URL("../../tests/fixtures/dem/ridge-utm.asc", import.meta.url));
  await page.setInputFiles("#terrain-file", dem);
  await page.waitForFunction(() => document.getElementById("terrain-info").textContent.includes("73 x 51"), null, { timeout: 20000 });
  const info = await page.locator("#terrain-info").textContent();
  check(info.includes("at 36.68038, -88.11921"), `the uploaded terrain has its position (${info})`);
  // The browser logs the one 422 (the rejected population of clearingChecks) and the
  // one 409 (the refused plan of downloadChecks); nothing else.
  const rejected = consoleErrors.filter((e) => /status of 422/.test(e));
  const refused = consoleErrors.filter((e) => /status of 409/.test(e));
  const other = consoleErrors.filter((e) => !/status of 4(22|09)/.test(e));
  check(other.length === 0 && rejected.length === 1 && refused.length === 1,
    `no console errors but the rejected submit and the refused plan (${consoleErrors.join(" | ")})`);
  check(elsewhere.length === 0, `no request leaves the server's origin (${elsewhere.join(" | ")})`);
  await holdingJob(jobId);
  await hostileJob(jobId);
  await docsPage();
  await layoutChecks(browser, check, base);
  await terrainChangeChecks(browser, check, base, jobId, dem);
  await failedJobChecks(browser, check, base, jobId);
  await infeasibleChecks(browser, check, base);
  await firstMinuteChecks(browser, check, base);
  await uploadChecks(browser, check, base);
  await reconnectChecks(browser, check, base);
  await largeChecks(browser, check, base);
  if (keyedBase) await keyedViewer();
  if (basemapBase) await basemapChecks(browser, check, basemapBase);
} finally {
  await browser.close();
}
console.log(`${passes} passed, ${failures} failed`);

async function newPage() {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1800 } });
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  return { page, errors };
}

// The job as the server sends it, with uav-1 holding (fleet-checks.mjs withHolding).
async function holdingJob(jobId) {
  const { page, errors } = await newPage();
  await page.route(/\/v1\/jobs\/[^/?]+(\?.*)?$/, async (route) => {
    const response = await route.fetch();
    await route.fulfill({ response, json: withHolding(await response.json()) });
  });
  await page.goto(`${base}/?job=${encodeURIComponent(jobId)}`, { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#flight-table tr").length > 1, null, { timeout: 20000 });
  const job = withHolding(await (await fetch(`${base}/v1/jobs/${encodeURIComponent(jobId)}`)).json());
  await holdingChecks(page, check, job);
  check(errors.length === 0, `no console errors with a holding pattern (${errors.join(" | ")})`);
  await page.close();
}

// The job as the server sends it, with markup prepended to every UAV id.
async function hostileJob(jobId) {
  const { page, errors } = await newPage();
  await page.route(/\/v1\/jobs\/[^/?]+(\?.*)?$/, async (route) => {
    const response = await route.fetch();
    const job = await response.json();
    for (const u of (job.mission || {}).uavs || []) u.id = HOSTILE + u.id;
    for (const t of (job.result || {}).tracks || []) t.uav_id = HOSTILE + t.uav_id;
    for (const a of ((job.result || {}).coordination || {}).arrivals || []) a.uav_id = HOSTILE + a.uav_id;
    await route.fulfill({ response, json: job });
  });
  await page.goto(`${base}/?job=${encodeURIComponent(jobId)}`, { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#cost-table tr").length > 1, null, { timeout: 20000 });
  await page.waitForTimeout(500);
  const first = await page.locator("#cost-table tr:nth-child(2) td").first().textContent();
  check(first.startsWith(HOSTILE), `a UAV id with markup shows as text (got ${JSON.stringify(first)})`);
  check(await page.locator("#views img").count() === 0, "no element was made from the UAV id");
  check(await page.evaluate(() => window.__xss) === undefined, "no script ran from the UAV id");
  check(errors.length === 0, `no console errors with markup in the data (${errors.join(" | ")})`);
  await page.close();
}

// /docs: Swagger UI starts from its own file under the page's policy.
async function docsPage() {
  const { page, errors } = await newPage();
  await page.goto(`${base}/docs`, { waitUntil: "load" });
  const shown = await page.waitForSelector(".opblock", { timeout: 20000 }).then(() => true, () => false);
  check(shown, "/docs shows the operations");
  const refused = errors.filter((e) => /Content Security Policy|Refused to/i.test(e));
  check(refused.length === 0, `/docs breaks no policy (${refused.join(" | ")})`);
  await page.close();
}

// The viewer against a server with an API key: asked once, kept for the tab.
async function keyedViewer() {
  const { page, errors } = await newPage();
  const events = [];
  page.on("response", (r) => {
    if (r.url().includes("/events")) events.push(`${r.status()} ${r.request().headers().authorization ? "keyed" : "no key"}`);
  });
  await page.goto(keyedBase + "/", { waitUntil: "load" });
  await page.waitForSelector("#key-form:not([hidden])", { timeout: 20000 });
  await page.fill("#api-key", apiKey);
  await page.click("#api-key-submit");
  await page.waitForFunction(() => document.querySelectorAll("#terrain-select option").length > 0, null, { timeout: 20000 });
  check(await page.locator("#key-form").isHidden(), "the key form is gone once the key is entered");
  await page.selectOption("#example-select", "paper-mission");
  // Loaded when its threats are (the default mission has none).
  await page.waitForFunction(() => {
    try { return JSON.parse(document.getElementById("mission-json").value).threats.length > 0; } catch (e) { return false; }
  }, null, { timeout: 10000 });
  await page.fill("#p-runs", "2");
  await page.fill("#p-iterations", "20");
  await page.click("#submit");
  await page.waitForFunction(() => document.getElementById("coordination-state").dataset.state !== "", null, { timeout: 60000 });
  const tracks = await page.locator("#map").getAttribute("data-track-count");
  check(tracks === "1", `planned through the keyed server (${tracks} track)`);
  check(events.includes("200 keyed"), `the events were read with the key (${events.join(", ")})`);
  await page.reload({ waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#terrain-select option").length > 0, null, { timeout: 20000 });
  check(await page.locator("#key-form").isHidden(), "the key is kept for the tab (not asked again)");
  const other = errors.filter((e) => !/status of 401/.test(e));
  check(other.length === 0, `no console errors but the first 401s (${other.join(" | ")})`);
  await page.close();
}
process.exit(failures === 0 ? 0 : 1);
