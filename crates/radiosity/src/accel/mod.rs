//! Ray queries over a scene: a BVH and visibility tests.
