openapi: 3.1.0
info:
  title: uav-planner
  description: 'Threat-avoiding 3D track planning for UAV teams: terrains, mission jobs on a worker pool, arrival coordination. Errors are RFC 9457 problems (`application/problem+json`) with a stable `code`.'
  license:
    name: MIT OR Apache-2.0
    identifier: MIT OR Apache-2.0
  version: 0.1.0
paths:
  /livez:
    get:
      tags:
      - health
      summary: The process is up.
      operationId: livez
      responses:
        '200':
          description: Alive
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - health
      summary: Prometheus metrics (send the API key when keys are set).
      operationId: metrics
      responses:
        '200':
          description: Prometheus text format
          content:
            text/plain:
              schema:
                type: string
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /readyz:
    get:
      tags:
      - health
      summary: |-
        The store answers (as its background check last found it: never waits for
        the database) and the server is not draining.
      operationId: readyz
      responses:
        '200':
          description: Ready
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: Draining, store unavailable or storage full
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /v1/basemap:
    get:
      tags:
      - basemap
      summary: The basemap the viewer may draw under terrains placed exactly on Earth.
      operationId: basemap_info
      responses:
        '200':
          description: 'The configured basemap (configured: false without one)'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/BasemapView'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/basemap/tiles/{z}/{x}/{y}:
    get:
      tags:
      - basemap
      summary: |-
        One tile of the `--basemap-mbtiles` file, XYZ-addressed (row 0 north; the file's
        TMS rows are flipped).
      operationId: basemap_tile
      parameters:
      - name: z
        in: path
        description: Zoom level, 0 to 30
        required: true
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: x
        in: path
        description: Column, 0 to 2^z - 1, from the west
        required: true
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: y
        in: path
        description: Row, 0 to 2^z - 1, from the north
        required: true
        schema:
          type: integer
          format: int32
          minimum: 0
      responses:
        '200':
          description: 'The tile''s bytes (PNG, JPEG or WebP: the Content-Type says which)'
          content:
            image/png:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
            image/jpeg:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
            image/webp:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
        '400':
          description: z, x or y not a whole number
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such tile, or no MBTiles basemap
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: z over 30, or x or y off the zoom's grid
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/coordination:
    post:
      tags:
      - coordination
      summary: Coordinates arrival times for given track lengths.
      operationId: coordinate_arrivals
      requestBody:
        description: '`{uavs: [{id, track_length_m, speed_mps?: {min, max}}], interval_s?: {min, max}}`'
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CoordinationRequest'
        required: true
      responses:
        '200':
          description: '`{state: simultaneous|sequential|infeasible, interval_s, arrivals, conflicts [{uav_ids, kind, pair_count, detail}]}` (at most 2 conflicts per UAV)'
          content:
            application/json:
              schema:
                type: object
        '400':
          description: Malformed JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: 'Without API keys: sent by a page of another origin (forbidden_origin)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Over max_json_bytes
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: 'Invalid field (also what the schema cannot say: a speed or interval range with min > max), or more UAVs than `max_uavs` (`limit_exceeded`)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs:
    get:
      tags:
      - jobs
      summary: Lists jobs, newest first.
      operationId: list_jobs
      parameters:
      - name: status
        in: query
        description: Only jobs with this status.
        required: false
        schema:
          $ref: '#/components/schemas/JobStatus'
      - name: limit
        in: query
        description: Page size, 1 to 100 (default 20).
        required: false
        schema:
          type: integer
          format: int32
          maximum: 100
          minimum: 1
      - name: cursor
        in: query
        description: '`next_cursor` of the previous page.'
        required: false
        schema:
          type: string
          pattern: ^[0-9]{1,18}$
      responses:
        '200':
          description: A page
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '400':
          description: Bad status, limit or cursor
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: limit out of range
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}:
    get:
      tags:
      - jobs
      summary: One job, with its result or problem once finished.
      operationId: get_job
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobView'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/cancel:
    post:
      tags:
      - jobs
      summary: Cancels a queued job, or stops a running one (it then ends as `canceled`).
      operationId: cancel_job
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '202':
          description: Canceled (queued) or stopping (running)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobView'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: 'Without API keys: sent by a page of another origin (forbidden_origin)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has finished
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Without API keys: a text/plain or form body (unsupported_media_type)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/events:
    get:
      tags:
      - jobs
      summary: Progress and status of a job as server-sent events, ending when it ends.
      operationId: job_events
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: Last-Event-ID
        in: header
        description: 'The `id` of the last event received, when reconnecting: events the client has (an id not above it) are not sent again, except the final status'
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '200':
          description: '`event: progress` `{phase, fraction}` and `event: status` `{id, status, error}`, each with an `id` that grows along the job''s life (the first event also carries `retry`, the reconnect delay in ms); it starts with the job''s status and, while it runs, its stored progress; the stream ends after the final status, or, when the server shuts down, after a `status` `queued` event with a `note` (the job resumes later: reconnect)'
          content:
            text/event-stream:
              schema:
                $ref: '#/components/schemas/JobEvent'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/layers/fused.json:
    get:
      tags:
      - exports
      summary: |-
        A job's fused terrain (the DEM with its threat mountains, what `fused.asc`
        holds), decimated for drawing.
      operationId: fused_view
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: max_cells
        in: query
        description: |-
          Largest number of samples returned (the window is decimated by the smallest
          whole stride that fits); 1 to 1 000 000, default 40 000.
        required: false
        schema:
          type: integer
          format: int64
          maximum: 1000000
          minimum: 1
      - name: x_min
        in: query
        description: West edge of the window, metres (planar frame); default the terrain's.
        required: false
        schema:
          type: number
          format: double
      - name: x_max
        in: query
        description: East edge of the window, metres; default the terrain's.
        required: false
        schema:
          type: number
          format: double
      - name: y_min
        in: query
        description: South edge of the window, metres; default the terrain's.
        required: false
        schema:
          type: number
          format: double
      - name: y_max
        in: query
        description: North edge of the window, metres; default the terrain's.
        required: false
        schema:
          type: number
          format: double
      responses:
        '200':
          description: Decimated fused terrain
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HeightsView'
        '400':
          description: Malformed query
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: max_cells out of range or a window off the terrain (`invalid_field`), or past --export-timeout (`export_timeout`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/layers/{file}:
    get:
      tags:
      - exports
      summary: 'A derived layer as an ESRI ASCII grid: `fused.asc`, `surface.asc` or `threat.asc`.'
      operationId: layer
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: file
        in: path
        description: '`fused.asc`, `surface.asc` or `threat.asc`'
        required: true
        schema:
          type: string
      responses:
        '200':
          description: ESRI ASCII grid
          content:
            text/plain:
              schema:
                type: string
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job or layer
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Past --export-timeout (`export_timeout`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/render.png:
    get:
      tags:
      - exports
      summary: The same map as PNG.
      operationId: render_png
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: PNG map
          content:
            image/png:
              schema:
                type: array
                items:
                  type: integer
                  format: int32
                  minimum: 0
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Past --export-timeout (`export_timeout`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/render.svg:
    get:
      tags:
      - exports
      summary: 'The map of a job as SVG: terrain shading, threats, tracks, markers, legend, scale.'
      operationId: render_svg
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: SVG map
          content:
            image/svg+xml:
              schema:
                type: string
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Past --export-timeout (`export_timeout`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/tracks.geojson:
    get:
      tags:
      - exports
      summary: |-
        Tracks as an RFC 7946 GeoJSON FeatureCollection: one LineString per UAV,
        `[lon, lat, h]` with `h` the height above the WGS 84 ellipsoid (AMSL + EGM96
        geoid undulation), with per-point times.
      operationId: tracks_geojson
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: GeoJSON
          content:
            application/geo+json:
              schema:
                type: object
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: The terrain has no geodetic origin (`no_geodetic_origin`), or past --export-timeout
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/tracks.kml:
    get:
      tags:
      - exports
      summary: Tracks as KML with absolute altitudes, one placemark per UAV.
      operationId: tracks_kml
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: KML
          content:
            application/vnd.google-earth.kml+xml:
              schema:
                type: string
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: The terrain has no geodetic origin, or past --export-timeout
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/tracks.planar.json:
    get:
      tags:
      - exports
      summary: |-
        The same tracks in the terrain's planar frame (`[x, y, z]` metres; not GeoJSON):
        a FeatureCollection-shaped JSON with `"coordinates": "planar"` and `"crs"`, for
        any terrain, positioned or not.
      operationId: tracks_planar
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: Planar tracks
          content:
            application/json:
              schema:
                type: object
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Past --export-timeout (`export_timeout`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/jobs/{id}/uavs/{uav_id}/{file}:
    get:
      tags:
      - exports
      summary: |-
        One UAV's flyable mission: `mission.plan` (QGroundControl JSON) or
        `mission.waypoints` (QGC WPL 110): take-off, ground speed, the route with pass
        radii, holding, end action (and the no-fly zones as geofence in `.plan`). A track
        whose constraint report is not ok is refused (`409 constraint_violation`, the
        problem's `violations` naming each) unless `?force=true`.
      operationId: uav_mission
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: uav_id
        in: path
        description: UAV id
        required: true
        schema:
          type: string
      - name: file
        in: path
        description: '`mission.plan` or `mission.waypoints`'
        required: true
        schema:
          type: string
      - name: force
        in: query
        description: |-
          Write the mission even when the track's constraint report is not ok (its
          `uav_planner` metadata then lists the violations). Default `false`:
          `409 constraint_violation`.
        required: false
        schema:
          type: boolean
      - name: altitude
        in: query
        description: |-
          The altitude frame of the positions: `amsl` (above mean sea level, the DEM's
          datum), `relative` (above home: `MAV_FRAME_GLOBAL_RELATIVE_ALT`) or `terrain`
          (above the DEM under each point: `MAV_FRAME_GLOBAL_TERRAIN_ALT`). Default
          `amsl`; `relative` on the `demo` terrain, whose heights are not the ground of
          the place it is put at (PX4 SITL's home), so its AMSL plans would sit below a
          simulator's home.
        required: false
        schema:
          $ref: '#/components/schemas/AltitudeQuery'
      responses:
        '200':
          description: The mission file
          content:
            text/plain:
              schema:
                type: string
        '400':
          description: Malformed query (`bad_request`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job, UAV or file
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The job has no result (`job_not_succeeded`), or the track breaks its constraints and `force` is not set (`constraint_violation`, with `violations`)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: The terrain has no geodetic origin, or past --export-timeout
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/missions:
    post:
      tags:
      - missions
      summary: Submits a mission as a planning job.
      operationId: create_mission
      parameters:
      - name: Idempotency-Key
        in: header
        description: 'Same key + same body: the same job; same key + another body: 422 (empty: ignored)'
        required: false
        schema:
          type:
          - string
          - 'null'
      requestBody:
        description: The mission JSON of the planning core (points as `{x, y}` or `{lat, lon}`), plus optional `terrain_id` (default `demo`) and `time_budget_s`
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/Mission'
        required: true
      responses:
        '202':
          description: Queued (committed)
          headers:
            Location:
              schema:
                type: string
              description: /v1/jobs/{id}
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobReceipt'
        '400':
          description: Malformed JSON or header
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: 'Without API keys: sent by a page of another origin (forbidden_origin)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Over max_json_bytes
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: 'Invalid field (also what the schema cannot say: a threat with neither radius_m nor peak; a range with min > max), unknown terrain, a target or start outside the terrain or on impassable terrain (no-data, a no-fly zone, over max_altitude_m: `out_of_bounds`), lat/lon on a terrain without a position (`no_geodetic_origin`), limit exceeded, idempotency key reused'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Queue full or shutting down
          headers:
            Retry-After:
              schema:
                type: integer
                format: int64
                minimum: 0
              description: Seconds
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/terrains:
    get:
      tags:
      - terrains
      summary: Lists the terrains.
      operationId: list_terrains
      responses:
        '200':
          description: Newest first
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TerrainList'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
    post:
      tags:
      - terrains
      summary: Registers a terrain.
      operationId: create_terrain
      parameters:
      - name: name
        in: query
        description: 'Display name (default: the id), 1 to 200 characters, not all blank.'
        required: false
        schema:
          type: string
          maxLength: 200
          minLength: 1
          pattern: \S
      - name: crs
        in: query
        description: |-
          The file's CRS, `EPSG:NNNN` (projected or geographic), optionally
          `+VVVV` for the heights' vertical CRS (e.g. `EPSG:2264+6360`): for an ESRI
          ASCII or Surfer grid, whose files name none; for a GeoTIFF it must be the
          file's own (422 otherwise). Coordinates, cell sizes and heights are then
          converted to metres and positions are exact. Not with `lat`/`lon` (422).
        required: false
        schema:
          type: string
        example: EPSG:32616
      - name: lat
        in: query
        description: |-
          Latitude (WGS 84, degrees north, -89 to 89) of the point named by `anchor`,
          for a terrain in an unknown local frame: places it approximately (the frame
          is taken as true-scale and north-up about that point; the bound is shown as
          `position.max_position_error_m`). With `lon` (422 without); not with `crs`.
        required: false
        schema:
          type: number
          format: double
          maximum: 89
          minimum: -89
      - name: lon
        in: query
        description: Longitude (WGS 84, degrees east, -180 to 180) of that point. With `lat`.
        required: false
        schema:
          type: number
          format: double
          maximum: 180
          minimum: -180
      - name: anchor
        in: query
        description: |-
          Which point `lat`/`lon` are for: `lower_left` (default; the terrain's `origin`
          corner) or `center` (the middle of its extent, which quarters the export error).
        required: false
        schema:
          type: string
          description: Which point of a terrain a geodetic position given at upload is for.
          enum:
          - lower_left
          - center
      requestBody:
        description: The raw DEM file (format detected from the bytes), or JSON `{name, synthetic}`
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SyntheticRequest'
          application/octet-stream:
            schema:
              type: array
              items:
                type: integer
                format: int32
                minimum: 0
        required: true
      responses:
        '201':
          description: Stored
          headers:
            Location:
              schema:
                type: string
              description: /v1/terrains/{id}
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TerrainView'
        '400':
          description: Malformed JSON or query
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: 'Without API keys: sent by a page of another origin (forbidden_origin)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Over max_upload_bytes, max_json_bytes, or a body over max_decode_bytes
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Unknown terrain format or multipart body
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid terrain (also a cell size, aspect ratio or extent out of bounds, named in `limit`), synthetic spec, lat/lon/anchor, crs (unsupported_crs for an unknown or unsupported one, invalid_terrain for one contradicting the file's), or over max_terrain_cells, max_decode_bytes or max_decode_ratio (a header declaring more decoded bytes than max_decode_ratio times the body)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '429':
          description: Too many requests
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Concurrent decodes hold the max_decode_bytes budget (decode_budget_full, with Retry-After)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/terrains/{id}:
    get:
      tags:
      - terrains
      summary: One terrain.
      operationId: get_terrain
      parameters:
      - name: id
        in: path
        description: Terrain id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The terrain
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TerrainView'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such terrain
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
    delete:
      tags:
      - terrains
      summary: Deletes a terrain that no queued or running job uses.
      operationId: delete_terrain
      parameters:
      - name: id
        in: path
        description: Terrain id
        required: true
        schema:
          type: string
      responses:
        '204':
          description: Deleted
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: 'Without API keys: sent by a page of another origin (forbidden_origin)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such terrain
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: A queued or running job uses it
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: 'Without API keys: a text/plain or form body (unsupported_media_type)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/terrains/{id}/heights:
    get:
      tags:
      - terrains
      summary: |-
        Decimated heights of a terrain, for drawing it: every `stride`-th cell of the
        window (default the whole terrain).
      operationId: terrain_heights
      parameters:
      - name: id
        in: path
        description: Terrain id
        required: true
        schema:
          type: string
      - name: max_cells
        in: query
        description: |-
          Largest number of samples returned (the window is decimated by the smallest
          whole stride that fits); 1 to 1 000 000, default 40 000.
        required: false
        schema:
          type: integer
          format: int64
          maximum: 1000000
          minimum: 1
      - name: x_min
        in: query
        description: West edge of the window, metres (planar frame); default the terrain's.
        required: false
        schema:
          type: number
          format: double
      - name: x_max
        in: query
        description: East edge of the window, metres; default the terrain's.
        required: false
        schema:
          type: number
          format: double
      - name: y_min
        in: query
        description: South edge of the window, metres; default the terrain's.
        required: false
        schema:
          type: number
          format: double
      - name: y_max
        in: query
        description: North edge of the window, metres; default the terrain's.
        required: false
        schema:
          type: number
          format: double
      responses:
        '200':
          description: Decimated heights
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/HeightsView'
        '400':
          description: Malformed query
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such terrain
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: max_cells out of range or a window off the terrain
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/terrains/{id}/lonlat:
    get:
      tags:
      - terrains
      summary: The WGS 84 positions of a grid of points over a terrain's extent.
      operationId: terrain_lon_lat
      parameters:
      - name: id
        in: path
        description: Terrain id
        required: true
        schema:
          type: string
      - name: n
        in: query
        description: Points along each side of the grid, 2 to 65 (default 17).
        required: false
        schema:
          type: integer
          format: int32
          maximum: 65
          minimum: 2
      responses:
        '200':
          description: The grid's positions
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LonLatGrid'
        '400':
          description: Malformed query
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such terrain
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: n out of range, or the terrain has no position on Earth (no_geodetic_origin)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
  /v1/terrains/{id}/position:
    get:
      tags:
      - terrains
      summary: The WGS 84 position of a planar point of a terrain.
      operationId: terrain_position
      parameters:
      - name: id
        in: path
        description: Terrain id
        required: true
        schema:
          type: string
      - name: x
        in: query
        description: Planar x of the point, metres east (the terrain's frame).
        required: true
        schema:
          type: number
          format: double
      - name: y
        in: query
        description: Planar y of the point, metres north.
        required: true
        schema:
          type: number
          format: double
      responses:
        '200':
          description: The point's position
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PointPosition'
        '400':
          description: Malformed query
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '401':
          description: API key missing or wrong
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such terrain
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '421':
          description: 'Without API keys: a Host this service does not answer for (unknown_host)'
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: x or y not finite, or the terrain has no position on Earth (no_geodetic_origin)
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - {}
      - bearer: []
components:
  schemas:
    Algorithm:
      type: string
      description: Which planner.
      enum:
      - astar
      - hybrid
      - optimal
    BasemapView:
      type: object
      description: The configured basemap.
      required:
      - configured
      properties:
        configured:
          type: boolean
          description: |-
            Whether a basemap is configured (`--basemap-mbtiles` or `--basemap-url`);
            without one every other field is null.
        source:
          type:
          - string
          - 'null'
          description: '`mbtiles` (tiles served by this server) or `url` (an online tile server).'
        tiles:
          type:
          - string
          - 'null'
          description: 'The tile URL template, with `{z}`, `{x}`, `{y}` (XYZ: row 0 north).'
        format:
          type:
          - string
          - 'null'
          description: '`png`, `jpeg` or `webp`; null for `--basemap-url`.'
        min_zoom:
          type:
          - integer
          - 'null'
          format: int32
          description: The coarsest zoom level with tiles.
          minimum: 0
        max_zoom:
          type:
          - integer
          - 'null'
          format: int32
          description: The finest zoom level with tiles.
          minimum: 0
        bounds:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: West, south, east, north (WGS 84 degrees) when the MBTiles metadata has them.
        attribution:
          type:
          - string
          - 'null'
          description: The text to show under the map (MBTiles `attribution`, or `--basemap-attribution`).
        name:
          type:
          - string
          - 'null'
          description: The tileset's name (MBTiles `name`).
    BoundsView:
      type: object
      description: The planar extent, metres.
      required:
      - min_x
      - min_y
      - max_x
      - max_y
      properties:
        min_x:
          type: number
          format: double
          description: West edge.
        min_y:
          type: number
          format: double
          description: South edge.
        max_x:
          type: number
          format: double
          description: East edge.
        max_y:
          type: number
          format: double
          description: North edge.
    CoarseToFine:
      type: object
      description: How a `hybrid` track was planned coarse to fine (docs/large-terrains.md).
      required:
      - factor
      - corridor_cells
      - widenings
      properties:
        factor:
          type: integer
          format: int64
          description: Coarse cells are `factor` x `factor` terrain cells.
          minimum: 0
        corridor_cells:
          type: integer
          format: int64
          description: |-
            Terrain cells of the last corridor searched (all of them when the search
            took the whole terrain).
          minimum: 0
        margin_cells:
          type: integer
          format: int64
          description: |-
            The widest margin of the last corridor, terrain cells: around the coarse
            track before any widening, around the places the track touched the
            corridor's edge after; absent when the search took the whole terrain.
          minimum: 0
        widenings:
          type: integer
          format: int64
          description: |-
            Times the corridor was widened because the track came within a cell of
            its edge.
          minimum: 0
    Code:
      type: string
      description: A stable machine error code (serialised snake_case in `code`).
      enum:
      - malformed_json
      - bad_request
      - unauthorized
      - forbidden_origin
      - unknown_host
      - not_found
      - method_not_allowed
      - terrain_in_use
      - job_finished
      - payload_too_large
      - unsupported_media_type
      - unsupported_terrain_format
      - invalid_field
      - limit_exceeded
      - unknown_terrain
      - out_of_bounds
      - unreachable
      - invalid_terrain
      - unsupported_crs
      - idempotency_key_reused
      - request_timeout
      - too_many_requests
      - queue_full
      - decode_budget_full
      - shutting_down
      - store_unavailable
      - insufficient_storage
      - job_timeout
      - job_panicked
      - job_abandoned
      - job_not_succeeded
      - no_geodetic_origin
      - export_timeout
      - constraint_violation
      - internal
    Constraints:
      type: object
      description: Flight constraints.
      properties:
        clearance_m:
          type: number
          format: double
          description: Metres above the smoothed terrain, [0, 1e5]; default 50.
          maximum: 100000
          minimum: 0
        max_climb_deg:
          type: number
          format: double
          description: Degrees, [0.1, 89.9]; default 60.
          maximum: 89.9
          minimum: 0.1
        max_turn_deg:
          type: number
          format: double
          description: Degrees, [0, 180]; default 60.
          maximum: 180
          minimum: 0
        max_altitude_m:
          type:
          - number
          - 'null'
          format: double
          description: Cells above this altitude are impassable; metres, [-1e5, 1e5].
          maximum: 100000
          minimum: -100000
        min_turn_radius_m:
          type:
          - number
          - 'null'
          format: double
          description: 'Metres, [0, 1e6]: a floor on the turn radius from `max_bank_deg`.'
          maximum: 1000000
          minimum: 0
        max_bank_deg:
          type: number
          format: double
          description: Largest bank angle, degrees, [1, 89]; default 30. Turn radius `v^2 / (g tan(bank))`.
          maximum: 89
          minimum: 1
        smoothing_cells:
          type: integer
          format: int64
          description: Box filter half-width, cells, [0, 50]; default 1.
          maximum: 50
          minimum: 0
    CoordinationRequest:
      type: object
      description: A coordination request.
      required:
      - uavs
      properties:
        uavs:
          type: array
          items:
            $ref: '#/components/schemas/CoordinationUav'
          description: At least one.
          minItems: 1
        interval_s:
          $ref: '#/components/schemas/IntervalRange'
          description: Allowed sequential interval, seconds; default `[0, 600]`.
    CoordinationUav:
      type: object
      description: One UAV to coordinate.
      required:
      - id
      - track_length_m
      properties:
        id:
          type: string
          description: Unique; the pattern of a mission's UAV ids.
          pattern: ^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$
        track_length_m:
          type: number
          format: double
          description: Track length, metres, in [1, 1e8].
          maximum: 100000000
          minimum: 1
        speed_mps:
          $ref: '#/components/schemas/SpeedRange'
          description: Speed range, m/s; default `[100, 150]`.
    Cost:
      type: object
      description: Cost weights.
      properties:
        threat_weight:
          type: number
          format: double
          description: '`beta`, in [0, 1]; default 0.5.'
          maximum: 1
          minimum: 0
    EndAction:
      type: string
      description: What a UAV does at the target.
      enum:
      - rtl
      - land
      - loiter
    FlownCandidate:
      type: object
      description: One candidate flown track.
      required:
      - cost
      - ok
      properties:
        cost:
          type: number
          format: double
          description: Its `J`.
        ok:
          type: boolean
          description: Whether its constraint report holds.
    Flyable:
      type: object
      description: How the flown track was made (docs/spec.md §8).
      required:
      - method
      - fillet
      - lattice_search
      properties:
        method:
          type: string
          description: |-
            `lattice` (the curvature-aware search) or `fillet` (the grid track shortcut
            and filleted): the lower `J` of the candidates whose reports hold.
          pattern: ^(lattice|fillet)$
        fillet:
          $ref: '#/components/schemas/FlownCandidate'
          description: 'The fillet candidate: `cost` (its `J`) and `ok` (its constraint report holds).'
        lattice:
          $ref: '#/components/schemas/FlownCandidate'
          description: The lattice candidate, when the search found and joined one.
        lattice_search:
          $ref: '#/components/schemas/LatticeRun'
          description: What the lattice search did.
    GeodeticAnchorView:
      type: object
      description: A planar point of the terrain tied to its WGS 84 position.
      required:
      - x_m
      - y_m
      - lat_deg
      - lon_deg
      - source
      properties:
        x_m:
          type: number
          format: double
          description: Planar x of the point, metres.
        y_m:
          type: number
          format: double
          description: Planar y of the point, metres.
        lat_deg:
          type: number
          format: double
          description: Its latitude, degrees north.
        lon_deg:
          type: number
          format: double
          description: Its longitude, degrees east.
        source:
          type: string
          description: |-
            `crs` (the terrain's CRS: the centre of its extent), `upload` (`?lat=&lon=`),
            or `file` (a geographic GeoTIFF stored before CRSs were read).
    Health:
      type: object
      description: '`/livez` and `/readyz`.'
      required:
      - status
      properties:
        status:
          type: string
          description: '`ok`, `draining` or `store_unavailable`.'
    HeightsView:
      type: object
      description: |-
        A grid decimated for drawing (`drawing::decimate`): `z[row][col]` at
        `(x[col], y[row])` (cell centres, metres; row 0 south), `null` for no-data.
      required:
      - stride
      - first_col
      - first_row
      - x
      - y
      - z
      properties:
        stride:
          type: integer
          format: int64
          description: Every `stride`-th cell is kept along both axes.
          minimum: 0
        first_col:
          type: integer
          format: int64
          description: The grid column of `x[0]` (the window's first; then every `stride`-th).
          minimum: 0
        first_row:
          type: integer
          format: int64
          description: The grid row of `y[0]` (row 0 south).
          minimum: 0
        x:
          type: array
          items:
            type: number
            format: double
          description: Column centres, metres east.
        y:
          type: array
          items:
            type: number
            format: double
          description: Row centres, metres north.
        z:
          type: array
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
          description: Heights, metres; `null` for no-data.
    Holding:
      type: string
      description: Whether UAVs may hold before the target.
      enum:
      - allow
      - none
    HoldingPattern:
      type: object
      description: A holding pattern before the target.
      required:
      - center
      - z
      - radius_m
      - at_point
      - start_t_s
      - hold_s
      - laps
      - speed_mps
      properties:
        center:
          $ref: '#/components/schemas/Waypoint'
          description: Centre of the orbit.
        z:
          type: number
          format: double
          description: Altitude of the orbit, metres.
        radius_m:
          type: number
          format: double
          description: Orbit radius, metres (at least the turn radius).
        at_point:
          type: integer
          format: int64
          description: Index of the track point where the UAV leaves the track to hold.
          minimum: 0
        start_t_s:
          type: number
          format: double
          description: When the holding starts, seconds from the mission's time zero.
        hold_s:
          type: number
          format: double
          description: 'How long the UAV holds, seconds: `laps` whole laps at `speed_mps`.'
        laps:
          type: integer
          format: int32
          description: Whole laps of the orbit.
          minimum: 0
        speed_mps:
          type: number
          format: double
          description: |-
            The speed the orbit is flown at, m/s, within the UAV's speed range (its turn
            radius at most `radius_m`).
        lap_s:
          type: number
          format: double
          description: |-
            Seconds per lap in wind (`hold_s = laps * lap_s`); absent in calm air, where
            a lap is `2 pi radius_m / speed_mps`.
    IntervalRange:
      type: object
      description: |-
        A range of the sequential arrival interval, seconds: both ends in [0, 86400],
        `min <= max`.
      required:
      - min
      - max
      properties:
        min:
          type: number
          format: double
          description: Lower end (inclusive).
          maximum: 86400
          minimum: 0
        max:
          type: number
          format: double
          description: Upper end (inclusive).
          maximum: 86400
          minimum: 0
    JobEvent:
      type: object
      description: |-
        One server-sent event of `GET /v1/jobs/{id}/events` (OpenAPI < 3.2: the schema
        describes each event).
      required:
      - event
      - data
      - id
      properties:
        event:
          type: string
          description: '`progress` or `status`.'
          pattern: ^(progress|status)$
        data:
          type: string
          description: |-
            JSON text: `{phase, fraction}` for `progress`; `{id, status, error}` for
            `status` (the last event, when the status is final). A stream closed by a
            server shutdown ends with `{id, status: "queued", error: null, note}`: the
            job resumes when a server runs again, so reconnect.
        id:
          type: string
          description: |-
            Grows along the job's life, across reconnects and replicas: send the last
            one received as `Last-Event-ID` when reconnecting.
          pattern: ^[0-9]{1,20}$
        retry:
          type:
          - integer
          - 'null'
          format: int64
          description: 'On the first event of a stream: the reconnect delay in milliseconds.'
          minimum: 0
    JobKind:
      type: string
      description: What a job does (fieldless; the payload is in [`Job::payload`]).
      enum:
      - plan
    JobList:
      type: object
      description: A page of jobs, newest first.
      required:
      - jobs
      properties:
        jobs:
          type: array
          items:
            $ref: '#/components/schemas/JobSummary'
          description: The jobs.
        next_cursor:
          type:
          - string
          - 'null'
          description: Pass as `cursor` for the next page; null on the last.
    JobReceipt:
      type: object
      description: The small receipt of an accepted mission.
      required:
      - id
      - kind
      - status
      - terrain_id
      - created_at
      - location
      properties:
        id:
          type: string
          description: Id.
        kind:
          $ref: '#/components/schemas/JobKind'
          description: Kind.
        status:
          $ref: '#/components/schemas/JobStatus'
          description: Status (`queued` for a new job).
        terrain_id:
          type: string
          description: The terrain.
        created_at:
          type: string
          description: Created, RFC 3339.
        location:
          type: string
          description: Where to poll.
    JobStatus:
      type: string
      description: The closed set of job states.
      enum:
      - queued
      - running
      - succeeded
      - failed
      - canceled
    JobSummary:
      type: object
      description: A job in a list (no result).
      required:
      - id
      - kind
      - status
      - terrain_id
      - progress
      - created_at
      properties:
        id:
          type: string
          description: Id.
        kind:
          $ref: '#/components/schemas/JobKind'
          description: Kind.
        status:
          $ref: '#/components/schemas/JobStatus'
          description: Status.
        terrain_id:
          type: string
          description: Terrain.
        progress:
          $ref: '#/components/schemas/ProgressView'
          description: Progress.
        created_at:
          type: string
          description: Created.
        finished_at:
          type:
          - string
          - 'null'
          description: Finished.
    JobView:
      type: object
      description: A job, in full.
      required:
      - id
      - kind
      - status
      - terrain_id
      - progress
      - created_at
      - attempts
      - cancel_requested
      properties:
        id:
          type: string
          description: Id.
        kind:
          $ref: '#/components/schemas/JobKind'
          description: Kind.
        status:
          $ref: '#/components/schemas/JobStatus'
          description: Status.
        terrain_id:
          type: string
          description: The terrain planned over.
        progress:
          $ref: '#/components/schemas/ProgressView'
          description: Progress.
        created_at:
          type: string
          description: Created, RFC 3339.
        started_at:
          type:
          - string
          - 'null'
          description: Started (last attempt).
        finished_at:
          type:
          - string
          - 'null'
          description: Finished.
        attempts:
          type: integer
          format: int32
          description: Times a worker took the job.
          minimum: 0
        cancel_requested:
          type: boolean
          description: A cancel was asked for.
        error:
          oneOf:
          - $ref: '#/components/schemas/Problem'
            description: The problem, when failed.
          - type: 'null'
        mission:
          type:
          - object
          - 'null'
          description: The mission as submitted.
        result:
          oneOf:
          - $ref: '#/components/schemas/PlanResult'
            description: The plan result (tracks, coordination, surface, seed), when succeeded.
          - type: 'null'
    LatLon:
      type: object
      description: |-
        A WGS 84 position, degrees (only on a terrain with a position on Earth; else
        `422 no_geodetic_origin`).
      required:
      - lat
      - lon
      properties:
        lat:
          type: number
          format: double
          description: Latitude, degrees north, in [-90, 90].
          maximum: 90
          minimum: -90
        lon:
          type: number
          format: double
          description: Longitude, degrees east, in [-180, 180].
          maximum: 180
          minimum: -180
    LatticeRun:
      type: object
      description: What the lattice search did for one track.
      required:
      - outcome
      - widenings
      - expanded
      - coarsening
      properties:
        outcome:
          type: string
          description: |-
            `found`, `no_track`, `over_budget` (the corridor is over the search's cell
            budget on every grid it may use, or its searches expanded 1,048,576 states
            before a track), `no_primitives` or `ends_not_joined`.
        scope:
          type:
          - string
          - 'null'
          description: '`corridor` or `whole_grid`; null when it did not run.'
        margin_cells:
          type:
          - integer
          - 'null'
          format: int64
          description: The corridor's margin around the grid track, lattice cells; null for the whole grid.
          minimum: 0
        widenings:
          type: integer
          format: int64
          description: Times the corridor was doubled.
          minimum: 0
        expanded:
          type: integer
          format: int64
          description: States expanded by its searches, all of them.
          minimum: 0
        coarsening:
          type: integer
          format: int64
          description: |-
            Terrain cells a side of a lattice cell: 1 when the lattice ran on the
            terrain's grid, `k` when on its minimum threat surface max-pooled over `k x k`
            blocks (a turn radius of 64 or more cells).
          minimum: 1
    LonLatGrid:
      type: object
      description: |-
        The WGS 84 positions of an `n` x `n` grid of planar points spanning a terrain's
        extent: point `[row][col]` is at `x = x_min + (x_max - x_min) col / (n - 1)`,
        `y = y_min + (y_max - y_min) row / (n - 1)` (row 0 south).
      required:
      - n
      - x_min_m
      - x_max_m
      - y_min_m
      - y_max_m
      - lon_deg
      - lat_deg
      - accuracy
      properties:
        n:
          type: integer
          format: int32
          description: Points along each side.
          minimum: 0
        x_min_m:
          type: number
          format: double
          description: The extent's west edge, planar metres.
        x_max_m:
          type: number
          format: double
          description: The extent's east edge.
        y_min_m:
          type: number
          format: double
          description: The extent's south edge.
        y_max_m:
          type: number
          format: double
          description: The extent's north edge.
        lon_deg:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: Longitudes, degrees east, `[row][col]`.
        lat_deg:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: Latitudes, degrees north, `[row][col]`.
        crs:
          type:
          - string
          - 'null'
          description: The terrain's horizontal CRS; null for a terrain placed by `?lat=&lon=`.
        accuracy:
          type: string
          description: |-
            `exact` (the terrain's CRS) or `approximate` (placed by `?lat=&lon=`, as the
            `demo`): a basemap lines up with an exact terrain only.
    Mission:
      type: object
      description: |-
        A mission request: the core's mission plus the envelope's `terrain_id` and
        `time_budget_s`. Unknown fields are refused (422 naming the field).
      required:
      - target
      - uavs
      properties:
        terrain_id:
          type:
          - string
          - 'null'
          description: The terrain to plan over; default `demo`.
        time_budget_s:
          type:
          - number
          - 'null'
          format: double
          description: Wall-clock budget, seconds, in [0.1, 86400], capped by `--job-timeout`.
          maximum: 86400
          minimum: 0.1
        target:
          $ref: '#/components/schemas/Point'
          description: The common target.
        approach_heading_deg:
          type: number
          format: double
          description: |-
            Heading every UAV arrives on at the target, degrees clockwise from the
            terrain's grid north, [0, 360]; free when omitted. Flown to the nearest of the
            curvature-aware search's 16 headings (docs/model.md, flyable tracks).
          maximum: 360
          minimum: 0
        uavs:
          type: array
          items:
            $ref: '#/components/schemas/Uav'
          description: The team, 1 to `--max-uavs`, ids unique.
          maxItems: 64
          minItems: 1
        threats:
          type: array
          items:
            $ref: '#/components/schemas/Threat'
          description: Threats, at most 100, ids unique.
          maxItems: 100
        no_fly_zones:
          $ref: '#/components/schemas/NoFlyZones'
          description: 'No-fly zones: an array (at most 100, ids unique) or a GeoJSON FeatureCollection.'
        planner:
          $ref: '#/components/schemas/Planner'
          description: Planner.
        cost:
          $ref: '#/components/schemas/Cost'
          description: Cost.
        constraints:
          $ref: '#/components/schemas/Constraints'
          description: Constraints.
        coordination:
          $ref: '#/components/schemas/MissionCoordination'
          description: Coordination.
        wind:
          $ref: '#/components/schemas/Wind'
          description: The wind (docs/model.md, "Wind"); default calm.
    MissionCoordination:
      type: object
      description: Arrival coordination settings.
      properties:
        interval_s:
          $ref: '#/components/schemas/IntervalRange'
          description: |-
            Range of the sequential interval, seconds; default
            `[separation.horizontal_m / slowest speed_mps.min, max(600, that)]`.
        separation:
          $ref: '#/components/schemas/Separation'
          description: Minimum separation between UAVs; default 300 m horizontally, 100 m vertically.
        holding:
          $ref: '#/components/schemas/Holding'
          description: '`allow` (default) or `none`.'
    NoFlyZone:
      type: object
      description: |-
        A no-fly zone: a circle (`center`, `radius_m`) or a polygon (`polygon`, optional
        `holes`), between an optional `floor_m` and `ceiling_m` (AMSL). A circle blocks
        the cells whose centres it covers; a polygon every cell it touches, and the
        flown track is checked against the polygon itself. Either holds only where the
        UAV would fly within its band widened by `constraints.clearance_m`. 422 for a
        zone with both shapes or neither, and for a polygon that is not simple (naming
        the vertex).
      properties:
        id:
          type:
          - string
          - 'null'
          description: Unique name (same pattern as a UAV's); default `Z1`, `Z2`, ... by position.
          pattern: ^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$
        center:
          oneOf:
          - $ref: '#/components/schemas/Point'
            description: Centre of a circle.
          - type: 'null'
        radius_m:
          type:
          - number
          - 'null'
          format: double
          description: Radius of a circle, metres, in [1, 1e6].
          maximum: 1000000
          minimum: 1
        polygon:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/Point'
          description: |-
            A polygon's outer ring: at least 3 vertices, all `{x, y}` or all `{lat, lon}`,
            not closed (the last joins the first), either orientation, no
            self-intersection; at most 10 000 vertices with the holes.
        holes:
          type: array
          items:
            type: array
            items:
              $ref: '#/components/schemas/Point'
          description: |-
            Holes of a polygon (at most 100), rings as `polygon`'s, inside it, apart from
            it and from each other.
        floor_m:
          type:
          - number
          - 'null'
          format: double
          description: Lowest altitude the zone holds at, metres AMSL; the ground when omitted.
          maximum: 100000
          minimum: -100000
        ceiling_m:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Highest altitude the zone holds at, metres AMSL (above `floor_m`); no top
            when omitted.
          maximum: 100000
          minimum: -100000
    NoFlyZones:
      oneOf:
      - type: array
        items:
          $ref: '#/components/schemas/NoFlyZone'
        description: The zones, at most 100, ids unique.
      - $ref: '#/components/schemas/ZoneFeatureCollection'
        description: A GeoJSON FeatureCollection.
      description: |-
        `no_fly_zones`: an array of zones, or a GeoJSON FeatureCollection (RFC 7946) of
        `Polygon` and `MultiPolygon` features in WGS 84 longitude and latitude, each
        polygon one zone (docs/model.md, "No-fly zones from GeoJSON").
    Peak:
      type: object
      description: A threat mountain's peak.
      required:
      - height_m
      - spread_m
      properties:
        height_m:
          type: number
          format: double
          description: Peak height, metres, in [-1e5, 1e5].
          maximum: 100000
          minimum: -100000
        spread_m:
          $ref: '#/components/schemas/Spread'
          description: Spreads, metres.
    PlanResult:
      type: object
      description: The result of a succeeded mission job.
      required:
      - tracks
      - coordination
      - surface
      - seed
      properties:
        tracks:
          type: array
          items:
            $ref: '#/components/schemas/Track'
          description: One track per UAV, in mission order.
        coordination:
          type: object
          description: |-
            Arrival coordination: `state`, `arrivals`, `interval_s`, `conflicts`,
            `closest_approach {horizontal_m, vertical_m, uav_ids, t_s}` and `resolution`
            (the separation steps taken).
        surface:
          $ref: '#/components/schemas/SurfaceSummary'
          description: The surface.
        seed:
          type: integer
          format: int64
          description: The seed every stochastic step drew from.
          minimum: 0
        timings_ms:
          type: object
          description: Wall-clock time per stage, milliseconds (only when asked for).
          additionalProperties:
            type: number
            format: double
          propertyNames:
            type: string
    PlannedWindow:
      type: object
      description: The window of the terrain a cropped mission was planned on.
      required:
      - col
      - row
      - cols
      - rows
      - attempts
      properties:
        col:
          type: integer
          format: int64
          description: First column of the terrain in the window.
          minimum: 0
        row:
          type: integer
          format: int64
          description: First row (row 0 south).
          minimum: 0
        cols:
          type: integer
          format: int64
          description: Columns.
          minimum: 0
        rows:
          type: integer
          format: int64
          description: Rows.
          minimum: 0
        attempts:
          type: integer
          format: int64
          description: |-
            Windows planned on: more than 1 when the first did not hold every path
            cheaper than the tracks found and was grown.
          minimum: 1
    Planner:
      type: object
      description: |-
        Planner settings. The maxima of the counts are the server's limits (here the
        defaults; the `/openapi.json` a server serves gives its own).
      properties:
        algorithm:
          $ref: '#/components/schemas/Algorithm'
          description: '`astar`, `hybrid` (default) or `optimal`.'
        population:
          type: integer
          format: int64
          description: ABC colony size, 4 to `--max-population`; default 50.
          maximum: 1000
          minimum: 4
        iterations:
          type: integer
          format: int64
          description: ABC iterations, 1 to `--max-iterations`; default 60.
          maximum: 5000
          minimum: 1
        waypoints:
          type: integer
          format: int64
          description: ABC waypoints, 1 to `--max-waypoints`; default 5.
          maximum: 100
          minimum: 1
        runs:
          type: integer
          format: int64
          description: Independent ABC runs, 1 to `--max-runs`; default 10.
          maximum: 200
          minimum: 1
        seed:
          type: integer
          format: int64
          description: Seed, 0 to 2^53 - 1; default 1.
          maximum: 9007199254740991
          minimum: 0
        abc_limit:
          type:
          - integer
          - 'null'
          format: int64
          description: Scout limit, 1 to 1e6; default food sources x waypoints.
          maximum: 1000000
          minimum: 1
        coarsening:
          type:
          - integer
          - 'null'
          format: int64
          description: |-
            Coarse-to-fine factor of `hybrid`, 1 to 32: 1 plans at full resolution (the
            method exactly); `k` plans on `k` x `k`-cell blocks first, then searches the
            exact optimum at full resolution in a corridor around that track
            (docs/large-terrains.md). Default: 1 on terrains up to 8 M cells, else the smallest
            `k` that brings the terrain to 2 M cells or fewer.
          maximum: 32
          minimum: 1
        crop_to_mission:
          type:
          - boolean
          - 'null'
          description: |-
            Plan on the window of the terrain the mission can use, grown until it holds
            every path cheaper than the tracks found (docs/large-terrains.md): `true`
            always, `false` never. Default: on terrains above 8 M cells. Never with
            `threat_weight` 1 for `optimal` and `hybrid` (length then bounds nothing).
    Point:
      oneOf:
      - $ref: '#/components/schemas/Xy'
        description: Planar metres.
      - $ref: '#/components/schemas/LatLon'
        description: WGS 84 degrees.
      description: |-
        A mission point: planar metres `{x, y}` or WGS 84 degrees `{lat, lon}`, exactly
        one of the two shapes (mixed or partial keys: 422 naming the point). Lat/lon is
        converted to the terrain's frame when the mission is submitted.
    PointPosition:
      type: object
      description: A planar point of a terrain and its position on Earth.
      required:
      - x_m
      - y_m
      - lat_deg
      - lon_deg
      - accuracy
      properties:
        x_m:
          type: number
          format: double
          description: Planar x, metres.
        y_m:
          type: number
          format: double
          description: Planar y, metres.
        lat_deg:
          type: number
          format: double
          description: Latitude, WGS 84 degrees north.
        lon_deg:
          type: number
          format: double
          description: Longitude, WGS 84 degrees east.
        crs:
          type:
          - string
          - 'null'
          description: |-
            The terrain's horizontal CRS (e.g. `EPSG:32633`); null for a terrain placed by
            `?lat=&lon=` at upload.
        accuracy:
          type: string
          description: |-
            `exact` (the terrain's CRS) or `approximate` (placed by `?lat=&lon=`), as in
            the terrain's `position.accuracy`.
    PositionView:
      type: object
      description: How a terrain's planar points convert to WGS 84 and back.
      required:
      - accuracy
      - planning_frame
      - max_position_error_m
      - frame_scale_error_ppm
      properties:
        accuracy:
          type: string
          description: |-
            `exact` (the terrain's CRS, from the file or `?crs=`: one PROJ-equivalent
            transform) or `approximate` (placed by `?lat=&lon=`: the local frame is taken
            as true-scale and north-up about that point).
        planning_frame:
          type: string
          description: The planning frame, a proj4 definition in metres (x east, y north).
        max_position_error_m:
          type: number
          format: double
          description: |-
            What is still approximate, metres: 0 for an exact CRS; for a terrain placed
            by `?lat=&lon=`, the largest position error over its extent of the
            transverse Mercator about the anchor (distance from the anchor, planar
            against ellipsoidal), assuming its frame is true-scale and north-up.
        frame_scale_error_ppm:
          type: number
          format: double
          description: |-
            The planning frame's largest scale error over the extent, parts per million
            (planned distances against distances on the ellipsoid; UTM is up to 400).
    Problem:
      type: object
      description: An RFC 9457 problem body (`application/problem+json`).
      required:
      - type
      - title
      - status
      - detail
      - code
      properties:
        type:
          type: string
          description: '`urn:uav-planner:problem:{code}`.'
        title:
          type: string
          description: Short, fixed per code.
        status:
          type: integer
          format: int32
          description: The HTTP status.
          minimum: 0
        detail:
          type: string
          description: What went wrong in this case.
        code:
          $ref: '#/components/schemas/Code'
          description: The stable machine code.
        field:
          type:
          - string
          - 'null'
          description: The JSON path of the field at fault, when there is one.
        limit:
          type:
          - string
          - 'null'
          description: The configured limit that was hit, when there is one.
        violations:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/ProblemViolation'
          description: The broken constraints (`constraint_violation` only).
    ProblemViolation:
      type: object
      description: One broken constraint of a track, as a `constraint_violation` problem names it.
      required:
      - uav_id
      - constraint
      - worst
      - limit
      - count
      - at_point
      properties:
        uav_id:
          type: string
          description: Which UAV's track.
        constraint:
          type: string
          description: Which constraint (as in the result's constraint report).
        worst:
          type: number
          format: double
          description: The worst value along the track.
        limit:
          type: number
          format: double
          description: The limit.
        count:
          type: integer
          description: How many points or segments break it.
          minimum: 0
        at_point:
          type: integer
          description: Index of the track point where it is worst.
          minimum: 0
    ProgressView:
      type: object
      description: A job's progress.
      required:
      - fraction
      properties:
        phase:
          type:
          - string
          - 'null'
          description: '`surface`, `planning`, `refining`, `coordinating`; null before it starts.'
        fraction:
          type: number
          format: double
          description: Fraction done, in [0, 1].
    RoutePoint:
      type: object
      description: 'A point an autopilot flies to: an end of the track or a turn.'
      required:
      - x
      - y
      - z
      - at_point
      - t_s
      properties:
        x:
          type: number
          format: double
          description: East, metres.
        y:
          type: number
          format: double
          description: North, metres.
        z:
          type: number
          format: double
          description: Altitude, metres (flying straight between route points is never below the flown track).
        lat:
          type: number
          format: double
          description: Latitude, WGS 84 degrees north; absent when the terrain has no position.
        lon:
          type: number
          format: double
          description: Longitude, WGS 84 degrees east; absent with `lat`.
        turn_radius_m:
          type: number
          format: double
          description: Radius of the turn flown at this corner, metres; absent at the ends.
        at_point:
          type: integer
          format: int64
          description: Index of the flown track point it is timed at.
          minimum: 0
        t_s:
          type: number
          format: double
          description: When the UAV passes, seconds from the mission's time zero.
    Separation:
      type: object
      description: Minimum separation between two UAVs.
      properties:
        horizontal_m:
          type: number
          format: double
          description: Metres, [0, 1e5]; default 300.
          maximum: 100000
          minimum: 0
        vertical_m:
          type: number
          format: double
          description: Metres, [0, 1e5]; default 100.
          maximum: 100000
          minimum: 0
    SpeedRange:
      type: object
      description: 'An airspeed range, m/s: both ends in [0.1, 1000], `min <= max`.'
      required:
      - min
      - max
      properties:
        min:
          type: number
          format: double
          description: Lower end (inclusive).
          maximum: 1000
          minimum: 0.1
        max:
          type: number
          format: double
          description: Upper end (inclusive).
          maximum: 1000
          minimum: 0.1
    Spread:
      type: object
      description: A radius or spread pair, metres, each in [1, 1e6].
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
          description: Along x.
          maximum: 1000000
          minimum: 1
        y:
          type: number
          format: double
          description: Along y.
          maximum: 1000000
          minimum: 1
    SurfaceSummary:
      type: object
      description: Facts about the surface the tracks were planned on.
      required:
      - min_m
      - max_m
      - impassable_cells
      - slope_limit
      properties:
        min_m:
          type: number
          format: double
          description: Lowest surface height, metres.
        max_m:
          type: number
          format: double
          description: Highest surface height, metres.
        impassable_cells:
          type: integer
          format: int64
          description: Cells no track may cross.
          minimum: 0
        slope_limit:
          type: number
          format: double
          description: '`tan(max_climb)` used for the slope limit.'
        window:
          oneOf:
          - $ref: '#/components/schemas/PlannedWindow'
            description: |-
              The window of the terrain the tracks were planned on, when the mission was
              cropped (`planner.crop_to_mission`); the figures above are the window's.
          - type: 'null'
    SyntheticBase:
      oneOf:
      - type: object
        description: Constant height.
        required:
        - height_m
        - kind
        properties:
          height_m:
            type: number
            format: double
            description: Metres, [-1e5, 1e5].
            maximum: 100000
            minimum: -100000
          kind:
            type: string
            enum:
            - flat
      - type: object
        description: 'Seeded fractal (value-noise fBm): heights in `[height_m, height_m + relief_m]`.'
        required:
        - height_m
        - relief_m
        - wavelength_m
        - octaves
        - persistence
        - seed
        - kind
        properties:
          height_m:
            type: number
            format: double
            description: Lowest height, metres, [-1e5, 1e5].
            maximum: 100000
            minimum: -100000
          relief_m:
            type: number
            format: double
            description: Highest minus lowest point, metres, [0, 1e5].
            maximum: 100000
            minimum: 0
          wavelength_m:
            type: number
            format: double
            description: Wavelength of the coarsest octave, metres, [1, 1e7].
            maximum: 10000000
            minimum: 1
          octaves:
            type: integer
            format: int32
            description: Octaves, 1 to 16 (each halves the wavelength).
            maximum: 16
            minimum: 1
          persistence:
            type: number
            format: double
            description: Amplitude ratio between octaves, [0, 1].
            maximum: 1
            minimum: 0
          seed:
            type: integer
            format: int64
            description: Seed of the noise lattice, 0 to 2^53 - 1.
            maximum: 9007199254740991
            minimum: 0
          kind:
            type: string
            enum:
            - fractal
      description: The base relief of a synthetic terrain.
    SyntheticPeak:
      type: object
      description: A peak fused into a synthetic terrain.
      required:
      - center
      - height_m
      - spread_m
      properties:
        center:
          $ref: '#/components/schemas/Xy'
          description: Centre.
        height_m:
          type: number
          format: double
          description: Peak height, metres, [-1e5, 1e5].
          maximum: 100000
          minimum: -100000
        spread_m:
          $ref: '#/components/schemas/Spread'
          description: Spreads, metres.
    SyntheticRequest:
      type: object
      description: A synthetic terrain request.
      required:
      - synthetic
      properties:
        name:
          type:
          - string
          - 'null'
          description: Display name, 1 to 200 characters, not all blank.
          maxLength: 200
          minLength: 1
          pattern: \S
        synthetic:
          $ref: '#/components/schemas/SyntheticSpec'
          description: '`{cols, rows, cell_m, origin?, base: {kind: flat|fractal, ...}, peaks?}`.'
      additionalProperties: false
    SyntheticSpec:
      type: object
      description: 'A synthetic terrain: `cols x rows` square cells (at most `--max-terrain-cells`).'
      required:
      - cols
      - rows
      - cell_m
      - base
      properties:
        cols:
          type: integer
          format: int64
          description: Columns, 1 to 2000.
          maximum: 2000
          minimum: 1
        rows:
          type: integer
          format: int64
          description: Rows, 1 to 2000.
          maximum: 2000
          minimum: 1
        cell_m:
          type: number
          format: double
          description: Cell size, metres, [0.1, 1e5].
          maximum: 100000
          minimum: 0.1
        origin:
          $ref: '#/components/schemas/Xy'
          description: Lower-left corner; default (0, 0).
        base:
          $ref: '#/components/schemas/SyntheticBase'
          description: The base relief.
        peaks:
          type: array
          items:
            $ref: '#/components/schemas/SyntheticPeak'
          description: Extra peaks, at most 100.
          maxItems: 100
    TerrainList:
      type: object
      description: The terrain list.
      required:
      - terrains
      properties:
        terrains:
          type: array
          items:
            $ref: '#/components/schemas/TerrainView'
          description: Newest first.
    TerrainView:
      type: object
      description: A stored terrain.
      required:
      - id
      - name
      - format
      - cols
      - rows
      - cell_size_m
      - origin
      - bounds
      - z_min
      - z_max
      - nodata_cells
      - sha256
      - created_at
      properties:
        id:
          type: string
          description: Id (`demo` for the demo terrain).
        name:
          type: string
          description: Name.
        format:
          type: string
          description: '`esri_ascii`, `surfer_dsaa`, `surfer_dsbb`, `surfer_dsrb`, `geotiff` or `synthetic`.'
        cols:
          type: integer
          format: int64
          description: Columns.
          minimum: 0
        rows:
          type: integer
          format: int64
          description: Rows.
          minimum: 0
        cell_size_m:
          $ref: '#/components/schemas/XyView'
          description: Cell size east and north, metres.
        origin:
          $ref: '#/components/schemas/XyView'
          description: Lower-left corner.
        bounds:
          $ref: '#/components/schemas/BoundsView'
          description: Extent.
        z_min:
          type: number
          format: double
          description: Lowest height, metres.
        z_max:
          type: number
          format: double
          description: Highest height, metres.
        nodata_cells:
          type: integer
          format: int64
          description: No-data cells.
          minimum: 0
        crs:
          type:
          - string
          - 'null'
          description: The horizontal CRS, named by the file or given as `?crs=` (e.g. `EPSG:32616`).
        vertical_crs:
          type:
          - string
          - 'null'
          description: The heights' vertical CRS (e.g. `EPSG:6360`), when known.
        height_unit_in_file:
          type:
          - string
          - 'null'
          description: |-
            The unit the file gave heights in (`metre`, `foot`, `us_survey_foot`); every
            height and cell size shown and planned is in metres. Null without a CRS.
        position:
          oneOf:
          - $ref: '#/components/schemas/PositionView'
            description: |-
              How positions on Earth are computed, when the terrain has one (needed by the
              GeoJSON, KML and QGC exports); null otherwise.
          - type: 'null'
        geodetic_anchor:
          oneOf:
          - $ref: '#/components/schemas/GeodeticAnchorView'
            description: |-
              A planar point with its WGS 84 position (the centre of a terrain with a CRS,
              or the point given at upload); null without a position.
          - type: 'null'
        sha256:
          type: string
          description: SHA-256 of the stored file (hex).
        created_at:
          type: string
          description: Created, RFC 3339.
    Threat:
      type: object
      description: A threat (circular range, inverse-fourth-power cost), optionally a mountain.
      required:
      - center
      properties:
        id:
          type:
          - string
          - 'null'
          description: Unique name (same pattern as a UAV's); default `T1`, `T2`, ... by position.
          pattern: ^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$
        center:
          $ref: '#/components/schemas/Point'
          description: Centre.
        radius_m:
          type:
          - number
          - 'null'
          format: double
          description: Radius, metres, in [1, 1e6]; required without a peak (422 otherwise).
          maximum: 1000000
          minimum: 1
        weight:
          type: number
          format: double
          description: Weight, in [0, 1e6]; default 1.
          maximum: 1000000
          minimum: 0
        peak:
          oneOf:
          - $ref: '#/components/schemas/Peak'
            description: Makes it a threat mountain.
          - type: 'null'
    ThreatExposure:
      type: object
      description: Time inside one threat's range.
      required:
      - threat_id
      - exposure_s
      properties:
        threat_id:
          type: string
          description: The threat's id.
        exposure_s:
          type: number
          format: double
          description: Seconds inside its range.
    Track:
      type: object
      description: One UAV's planned track.
      required:
      - uav_id
      - algorithm
      - points
      - route
      - waypoints
      - length_m
      - cost
      - grid_cost
      - grid_length_m
      - turn_radius_m
      - speed_mps
      - launch_time_s
      - threat_exposure_s
      - end
      - constraints
      - convergence
      - expanded_nodes
      properties:
        uav_id:
          type: string
          description: Which UAV.
        algorithm:
          type: string
          description: '`astar`, `hybrid` or `optimal`.'
        points:
          type: array
          items:
            $ref: '#/components/schemas/TrackPoint'
          description: |-
            The flown 3D track: straight legs and turn arcs (radius at least
            `turn_radius_m`), sampled at most one cell apart, exact start to exact target.
        route:
          type: array
          items:
            $ref: '#/components/schemas/RoutePoint'
          description: 'The points an autopilot flies: the ends and one per turn.'
        waypoints:
          type: array
          items:
            $ref: '#/components/schemas/Waypoint'
          description: The ABC waypoints (hybrid only; empty otherwise).
        length_m:
          type: number
          format: double
          description: 3D length along the points, metres.
        cost:
          type: object
          description: 'Cost of the flown track: `fuel`, `height`, `threat`, `total`.'
        grid_cost:
          type: object
          description: Cost of the planner's grid track before smoothing (the method's output).
        grid_length_m:
          type: number
          format: double
          description: 3D length of the grid track, metres.
        turn_radius_m:
          type: number
          format: double
          description: The minimum turn radius the track was made for, metres.
        speed_mps:
          type: number
          format: double
          description: The speed flown, m/s (coordinated, or the maximum when infeasible).
        launch_time_s:
          type: number
          format: double
          description: Take-off time, seconds from the mission's time zero.
        holding:
          $ref: '#/components/schemas/HoldingPattern'
          description: The holding pattern, when the UAV holds.
        threat_exposure_s:
          type: array
          items:
            $ref: '#/components/schemas/ThreatExposure'
          description: Seconds inside each threat's range, in threat order.
        end:
          type: string
          description: '`rtl`, `land` or `loiter`.'
        constraints:
          type: object
          description: 'The constraint report: `ok` and the `checks`.'
        convergence:
          type: array
          items:
            type: number
            format: double
          description: Best-so-far straight-track `J` per ABC iteration (hybrid only).
        stats:
          type: object
          description: Spread of the ABC objective over runs (hybrid only).
        expanded_nodes:
          type: integer
          format: int64
          description: Grid nodes the searches expanded.
          minimum: 0
        coarse_to_fine:
          $ref: '#/components/schemas/CoarseToFine'
          description: What the coarse-to-fine search did (only when `hybrid` planned coarse to fine).
        flyable:
          $ref: '#/components/schemas/Flyable'
          description: |-
            How the flown track was made: `method` (`lattice` or `fillet`), each
            candidate's `J` and whether its report holds, what the lattice search did
            (docs/model.md, flyable tracks).
        timings_ms:
          type: object
          description: Wall-clock time per stage, milliseconds (only when asked for).
          additionalProperties:
            type: number
            format: double
          propertyNames:
            type: string
    TrackPoint:
      type: object
      description: A 3D track point.
      required:
      - x
      - y
      - z
      - agl_m
      - t_s
      properties:
        x:
          type: number
          format: double
          description: East, metres (the terrain's planar frame).
        y:
          type: number
          format: double
          description: North, metres.
        z:
          type: number
          format: double
          description: |-
            Altitude, metres, on the DEM's vertical datum (above mean sea level for the
            usual DEMs).
        lat:
          type: number
          format: double
          description: |-
            Latitude, WGS 84 degrees north; absent when the terrain has no position on
            Earth (the same conversion as every export's).
        lon:
          type: number
          format: double
          description: Longitude, WGS 84 degrees east; absent with `lat`.
        agl_m:
          type: number
          format: double
          description: |-
            Height above the ground, metres: `z` minus the raw DEM's bilinear height
            under the point (not the fused terrain with the threat mountains).
        t_s:
          type: number
          format: double
          description: |-
            When the UAV is here, seconds from the mission's time zero (launch time,
            flight at its speed and any holding before this point included).
        groundspeed_mps:
          type: number
          format: double
          description: |-
            Ground speed, m/s, on the leg from this point to the next (the last point:
            the leg into it) at the track's airspeed in the mission's wind; absent in
            calm air (where it is the track's `speed_mps`).
    Uav:
      type: object
      description: One UAV.
      required:
      - id
      - start
      properties:
        id:
          type: string
          description: Unique; 1 to 64 of `A-Z a-z 0-9 . _ -`, no leading dot (a path segment of its exports).
          pattern: ^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$
        start:
          $ref: '#/components/schemas/Point'
          description: Take-off point (on the terrain).
        speed_mps:
          $ref: '#/components/schemas/SpeedRange'
          description: Airspeed range, m/s; default `[100, 150]`.
        launch_time_s:
          type: number
          format: double
          description: Take-off time, seconds after the mission's time zero, [0, 86400]; default 0.
          maximum: 86400
          minimum: 0
        end:
          $ref: '#/components/schemas/EndAction'
          description: 'What the UAV does at the target: `rtl` (default), `land` or `loiter`.'
        start_heading_deg:
          type: number
          format: double
          description: |-
            Heading it leaves the start on (a launcher or runway), degrees clockwise from
            the terrain's grid north, [0, 360]; free when omitted. Flown to the nearest
            of the curvature-aware search's 16 headings (docs/model.md, flyable tracks).
          maximum: 360
          minimum: 0
    Waypoint:
      type: object
      description: An ABC waypoint (hybrid tracks).
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
          description: East, metres.
        y:
          type: number
          format: double
          description: North, metres.
        lat:
          type: number
          format: double
          description: Latitude, WGS 84 degrees north; absent when the terrain has no position.
        lon:
          type: number
          format: double
          description: Longitude, WGS 84 degrees east; absent with `lat`.
    Wind:
      type: object
      description: |-
        The wind: uniform (`speed_mps`, `from_deg`) or by altitude (`layers`, linear
        in the wind vector between layers, constant beyond the ends; `speed_mps` then
        0). Every UAV flies one constant airspeed and its ground speed follows from the
        wind; the strongest wind must be below every UAV's `speed_mps.min` (422
        otherwise). Default: calm.
      properties:
        speed_mps:
          type: number
          format: double
          description: Wind speed, m/s, in [0, 60]; default 0.
          maximum: 60
          minimum: 0
        from_deg:
          type: number
          format: double
          description: |-
            Where the wind blows from, degrees clockwise from true north (turned to the
            terrain's grid north at its centre), [0, 360]; default 0.
          maximum: 360
          minimum: 0
        layers:
          type: array
          items:
            $ref: '#/components/schemas/WindLayer'
          description: The wind by altitude, at most 100 layers.
          maxItems: 100
    WindLayer:
      type: object
      description: One layer of a layered wind.
      required:
      - altitude_m
      - speed_mps
      - from_deg
      properties:
        altitude_m:
          type: number
          format: double
          description: |-
            Altitude, metres on the DEM's vertical datum (AMSL), in [-1e5, 1e5]; the
            layers in strictly increasing altitude.
          maximum: 100000
          minimum: -100000
        speed_mps:
          type: number
          format: double
          description: Wind speed, m/s, in [0, 60].
          maximum: 60
          minimum: 0
        from_deg:
          type: number
          format: double
          description: Where the wind blows from, degrees clockwise from true north, [0, 360].
          maximum: 360
          minimum: 0
    Xy:
      type: object
      description: A planar position in the terrain's frame, metres.
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
          description: East, in [-1e8, 1e8].
          maximum: 100000000
          minimum: -100000000
        y:
          type: number
          format: double
          description: North, in [-1e8, 1e8].
          maximum: 100000000
          minimum: -100000000
    XyView:
      type: object
      description: A planar point, metres.
      required:
      - x
      - y
      properties:
        x:
          type: number
          format: double
          description: East.
        y:
          type: number
          format: double
          description: North.
    ZoneFeature:
      type: object
      description: 'A GeoJSON feature: one zone per polygon.'
      required:
      - type
      - geometry
      properties:
        type:
          type: string
          description: '`Feature`.'
          pattern: ^Feature$
        id:
          type:
          - string
          - 'null'
          description: The zone's id (a string or a number; a MultiPolygon's zones add `-1`, `-2`, ...).
        geometry:
          type: object
          description: |-
            `{type: "Polygon" | "MultiPolygon", coordinates}`: linear rings of `[lon, lat]`
            positions (an altitude after them is ignored), closed, the outer ring first.
        properties:
          type:
          - object
          - 'null'
          description: |-
            The band: `floor_m`/`ceiling_m` (metres AMSL), or ED-269 style
            `lowerLimit`/`upperLimit` with `uomDimensions` `M` or `FT` and
            `lowerVerticalReference`/`upperVerticalReference` `AMSL`; `id` when the feature
            has none; other properties are ignored.
    ZoneFeatureCollection:
      type: object
      description: A GeoJSON FeatureCollection of zones.
      required:
      - type
      - features
      properties:
        type:
          type: string
          description: '`FeatureCollection`.'
          pattern: ^FeatureCollection$
        features:
          type: array
          items:
            $ref: '#/components/schemas/ZoneFeature'
          description: The features, each a `Polygon` or `MultiPolygon`.
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
tags:
- name: terrains
  description: Terrain uploads
- name: missions
  description: Mission submission
- name: jobs
  description: Planning jobs
- name: coordination
  description: Arrival coordination
- name: exports
  description: Maps, tracks and flyable missions of a succeeded job
- name: basemap
  description: The map drawn under the terrain
- name: health
  description: Probes and metrics
