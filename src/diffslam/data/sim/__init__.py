"""The synthetic LiDAR world: terrain, road, static scene, moving actors, the ego drive and the ray caster."""
