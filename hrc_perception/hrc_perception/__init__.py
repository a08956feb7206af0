"""RGB-D point cloud to torso plane plus union-of-spheres human model, and the perception node."""
