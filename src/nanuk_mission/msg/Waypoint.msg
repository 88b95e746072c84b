# One waypoint of a mission (nanuk_mission/Mission.action).
uint8 FRAME_MAP = 0      # x, y in the map frame (m, x east, y north; REP-103/105)
uint8 FRAME_WGS84 = 1    # lat, lon in WGS84 (degrees); needs a georeference (the bundle, or ~origin_lat/lon)
uint8 frame
float64 x                # m (FRAME_MAP)
float64 y                # m (FRAME_MAP)
float64 lat              # degrees north (FRAME_WGS84)
float64 lon              # degrees east (FRAME_WGS84)
float32 tolerance        # arrival radius (m); 0 = the node's ~default_tolerance_m
string name              # optional label (files: the feature's / wpt's name), shown in errors and markers
