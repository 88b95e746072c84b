"""nanuk_description: the vehicle's URDF (urdf/nanuk.urdf) and its dimensions (dimensions.vehicle_dimensions)."""
