//! Geometric queries, one question for one pair of inputs a file.

pub mod mesh_mesh;
pub mod point_box;
pub mod point_mesh;
pub mod point_mesh_packet;
pub mod point_triangle;
pub mod ray_triangle;
pub mod segment_mesh;
pub mod self_intersection;
pub mod slack;
pub mod triangle_box;
pub mod triangle_distance;
pub mod triangle_triangle;
