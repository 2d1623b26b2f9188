//! Ray-cast form factors (placeholder until the BVH lands).
