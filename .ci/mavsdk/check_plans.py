"""Imports the QGC plans of a three-UAV job with MAVSDK and checks them.

Usage: check_plans.py BASE_URL REPO_ROOT

Uploads the ridge fixture (tests/fixtures/dem/ridge-utm.tif), submits
examples/ridge-3uav.json on it with every UAV at 25-35 m/s, waits for the job,
downloads each UAV's mission.plan and imports it with MAVSDK's
MissionRaw.import_qgroundcontrol_mission_from_string (the mavsdk 4.x C-library
bindings; the plugin needs a System, so a second in-process MAVSDK instance plays
the autopilot over UDP on the loopback: no vehicle, no simulator). Each import must
give: the plan's item count and commands in order (take-off, airspeed, the
waypoints, the end action), every item's frame and params, every position equal
to the plan's (MAVLink int 1e-7 degrees, float altitude), the plan's waypoints
equal to the job's route, one fence-exclusion circle per circle zone, one
exclusion polygon per polygon zone and the terrain's extent as an inclusion polygon;
and the same plans written ?altitude=relative and ?altitude=terrain imported with
their frames (3 and 10) and altitudes.
Exits 1 naming the first mismatch (a plan refused with 409 constraint_violation
included; MAVSDK_CHECK_FORCE=1 downloads with ?force=true).
"""

import json
import math
import os
import socket
import sys
import time
import urllib.error
import urllib.request

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw import MissionRaw

NAV_WAYPOINT, NAV_TAKEOFF, DO_CHANGE_SPEED = 16, 22, 178
END_ACTIONS = {20: "rtl", 21: "land", 17: "loiter"}
# MAV_FRAME_GLOBAL, _RELATIVE_ALT and _TERRAIN_ALT: the frames of ?altitude=amsl,
# relative and terrain.
POSITION_FRAMES = {0: "amsl", 3: "relative", 10: "terrain"}
FENCE_VERTEX_INCLUSION, FENCE_VERTEX_EXCLUSION = 5001, 5002
FENCE_CIRCLE_EXCLUSION = 5004
# A polygon zone beside the example's circle (a square of 1.2 km around the town):
# the plans then carry an exclusion polygon too, beside the terrain's inclusion one.
TOWN_SQUARE = {"id": "town-square", "polygon": [
    {"x": 402000, "y": 4063300}, {"x": 403200, "y": 4063300}, {"x": 403200, "y": 4064500}, {"x": 402000, "y": 4064500}]}
JOB_TIMEOUT_S = 240


def fail(msg):
    print(f"mavsdk-check: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def request(base, path, body=None, content_type=None):
    req = urllib.request.Request(base + path, data=body)
    if content_type:
        req.add_header("content-type", content_type)
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def plan_job(base, root):
    with open(f"{root}/tests/fixtures/dem/ridge-utm.tif", "rb") as f:
        # urllib would label the bytes a form (application/x-www-form-urlencoded),
        # which the service refuses without an API key: name them.
        st, body = request(base, "/v1/terrains?name=ridge", f.read(), "application/octet-stream")
    if st != 201:
        fail(f"terrain upload: {st} {body[:300]!r}")
    with open(f"{root}/examples/ridge-3uav.json") as f:
        mission = json.load(f)
    mission["terrain_id"] = json.loads(body)["id"]
    for uav in mission["uavs"]:
        uav["speed_mps"] = {"min": 25, "max": 35}
    mission["no_fly_zones"].append(TOWN_SQUARE)
    st, body = request(base, "/v1/missions", json.dumps(mission).encode(), "application/json")
    if st != 202:
        fail(f"mission submit: {st} {body[:300]!r}")
    job_id = json.loads(body)["id"]
    ends = time.monotonic() + JOB_TIMEOUT_S
    while time.monotonic() < ends:
        st, body = request(base, f"/v1/jobs/{job_id}")
        job = json.loads(body)
        if job["status"] in ("succeeded", "failed", "canceled"):
            break
        time.sleep(0.5)
    if job["status"] != "succeeded":
        fail(f"job {job_id} is {job['status']}: {json.dumps(job.get('problem'))}")
    return job_id, job["result"], mission


def connect_gcs():
    """A ground-station MAVSDK with a System: an autopilot MAVSDK on the loopback."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    autopilot = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    gcs = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    gcs.add_any_connection(f"udpin://127.0.0.1:{port}")
    autopilot.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = gcs.first_autopilot(10.0)
    if system is None:
        fail("no MAVSDK system appeared on the loopback within 10 s")
    return autopilot, gcs, system


def same_param(got, want):
    if want is None:
        return math.isnan(got)
    return math.isclose(got, want, rel_tol=1e-6, abs_tol=1e-6)


def to_e7(deg):
    return int(round(deg * 1e7))


def check_items(uav, plan, imported):
    items = plan["mission"]["items"]
    if len(imported) != len(items):
        fail(f"{uav}: MAVSDK imported {len(imported)} items, the plan has {len(items)}")
    commands = [i["command"] for i in items]
    got_commands = [i.command for i in imported]
    if got_commands != commands:
        fail(f"{uav}: commands {got_commands} != plan {commands}")
    if commands[:2] != [NAV_TAKEOFF, DO_CHANGE_SPEED]:
        fail(f"{uav}: the plan starts with {commands[:2]}, not take-off and speed change")
    if commands[-1] not in END_ACTIONS:
        fail(f"{uav}: last command {commands[-1]} is no end action")
    if imported[1].param1 != 0.0:
        fail(f"{uav}: DO_CHANGE_SPEED speed type {imported[1].param1}, not 0 (airspeed)")
    for k, (item, got) in enumerate(zip(items, imported)):
        p = item["params"]
        if got.frame != item["frame"]:
            fail(f"{uav} item {k}: frame {got.frame} != {item['frame']}")
        params = [got.param1, got.param2, got.param3, got.param4]
        if not all(same_param(g, w) for g, w in zip(params, p[:4])):
            fail(f"{uav} item {k}: params {params} != plan {p[:4]}")
        if item["frame"] in POSITION_FRAMES:
            if (got.x, got.y) != (to_e7(p[4]), to_e7(p[5])):
                fail(f"{uav} item {k}: position {got.x, got.y} != plan {to_e7(p[4]), to_e7(p[5])}")
            if not math.isclose(got.z, p[6], abs_tol=1e-3):
                fail(f"{uav} item {k}: altitude {got.z} != plan {p[6]}")
    return sum(1 for c in commands if c == NAV_WAYPOINT)


def check_route(uav, plan, track):
    waypoints = [i["params"] for i in plan["mission"]["items"] if i["command"] == NAV_WAYPOINT]
    route = track["route"][1:]
    if len(waypoints) != len(route):
        fail(f"{uav}: {len(waypoints)} waypoints for {len(route)} route points after the start")
    for k, (p, r) in enumerate(zip(waypoints, route)):
        if abs(p[4] - r["lat"]) > 1e-9 or abs(p[5] - r["lon"]) > 1e-9 or abs(p[6] - r["z"]) > 1e-6:
            fail(f"{uav} waypoint {k}: {p[4:]} is not route point {r}")
        if abs(abs(p[2]) - (r.get("turn_radius_m") or 0.0)) > 1e-6:
            fail(f"{uav} waypoint {k}: pass radius {p[2]} != turn radius {r.get('turn_radius_m')}")


def fence_shapes(fence):
    """The imported fence items as circles [(command, x, y, radius)] and polygons
    [(command, [(x, y), ...])], each in the order imported."""
    circles, polygons, k = [], [], 0
    while k < len(fence):
        item = fence[k]
        if item.command in (FENCE_VERTEX_INCLUSION, FENCE_VERTEX_EXCLUSION):
            n = int(item.param1)
            vertices = fence[k:k + n]
            if n < 3 or len(vertices) != n or any(v.command != item.command for v in vertices):
                fail(f"fence polygon at item {k}: {n} vertices announced, {[vars(v) for v in vertices]}")
            polygons.append((item.command, [(v.x, v.y) for v in vertices]))
            k += n
        else:
            circles.append((item.command, item.x, item.y, item.param1))
            k += 1
    return circles, polygons


def check_fence(uav, plan, fence, zones):
    circles = plan["geoFence"]["circles"]
    polygons = plan["geoFence"]["polygons"]
    circle_zones = [z for z in zones if "radius_m" in z]
    if len(circles) != len(circle_zones) or len(polygons) != 1 + len(zones) - len(circle_zones):
        fail(f"{uav}: {len(circles)} circles, {len(polygons)} polygons for {len(zones)} no-fly zones and the extent")
    got_circles, got_polygons = fence_shapes(fence)
    if len(got_circles) != len(circles) or len(got_polygons) != len(polygons):
        fail(f"{uav}: imported {len(got_circles)} circles and {len(got_polygons)} polygons")
    for c, (command, x, y, radius) in zip(circles, got_circles):
        lat, lon = c["circle"]["center"]
        if command != FENCE_CIRCLE_EXCLUSION or (x, y) != (to_e7(lat), to_e7(lon)):
            fail(f"{uav}: fence circle {(command, x, y)} is not exclusion circle {c}")
        if not math.isclose(radius, c["circle"]["radius"], rel_tol=1e-6):
            fail(f"{uav}: fence radius {radius} != {c['circle']['radius']}")
    for p, (command, vertices) in zip(polygons, got_polygons):
        want = FENCE_VERTEX_INCLUSION if p["inclusion"] else FENCE_VERTEX_EXCLUSION
        if command != want or vertices != [(to_e7(lat), to_e7(lon)) for lat, lon in p["polygon"]]:
            fail(f"{uav}: fence polygon {command} {vertices} is not {p}")
    if not polygons[0]["inclusion"] or any(p["inclusion"] for p in polygons[1:]):
        fail(f"{uav}: the first polygon must be the terrain's inclusion, the others exclusions")


def main():
    base, root = sys.argv[1], sys.argv[2]
    job_id, result, mission = plan_job(base, root)
    autopilot, gcs, system = connect_gcs()
    mission_raw = MissionRaw(system)
    for track in result["tracks"]:
        uav = track["uav_id"]
        force = "?force=true" if os.environ.get("MAVSDK_CHECK_FORCE") == "1" else ""
        st, body = request(base, f"/v1/jobs/{job_id}/uavs/{uav}/mission.plan{force}")
        if st != 200:
            fail(f"{uav}: mission.plan answered {st}: {body[:2000].decode(errors='replace')}")
        plan = json.loads(body)
        imported = mission_raw.import_qgroundcontrol_mission_from_string(body.decode())
        waypoints = check_items(uav, plan, imported.mission_items)
        check_route(uav, plan, track)
        check_fence(uav, plan, imported.geofence_items, mission.get("no_fly_zones", []))
        for name in ("relative", "terrain"):
            sep = "&" if force else "?"
            st, framed = request(base, f"/v1/jobs/{job_id}/uavs/{uav}/mission.plan{force}{sep}altitude={name}")
            if st != 200:
                fail(f"{uav}: mission.plan?altitude={name} answered {st}")
            framed_plan = json.loads(framed)
            check_items(uav, framed_plan, mission_raw.import_qgroundcontrol_mission_from_string(framed.decode()).mission_items)
            frames = {i["frame"] for i in framed_plan["mission"]["items"] if i["frame"] in POSITION_FRAMES}
            if {POSITION_FRAMES[f] for f in frames} != {name}:
                fail(f"{uav}: ?altitude={name} wrote the frames {sorted(frames)}")
        end = END_ACTIONS[plan["mission"]["items"][-1]["command"]]
        print(
            f"mavsdk-check: {uav}: imported {len(imported.mission_items)} items "
            f"({waypoints} waypoints, end {end}), {len(imported.geofence_items)} fence items, "
            f"speed {plan['mission']['cruiseSpeed']:.2f} m/s, turn radius {track['turn_radius_m']:.1f} m"
        )
    del mission_raw, system
    gcs.destroy()
    autopilot.destroy()
    print(f"mavsdk-check: {len(result['tracks'])} plans imported by MAVSDK and equal to the plans")


if __name__ == "__main__":
    main()
