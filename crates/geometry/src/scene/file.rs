//! Scene files: a small JSON object listing instances, each a mesh file (relative to the scene
//! file's folder, or absolute) and its placement as `collide` takes B's:
//!
//! ```json
//! {"instances": [
//!   {"mesh": "armadillo.off"},
//!   {"mesh": "sphere_642.obj", "translate": [0.5, 0, 0], "rotate": [0, 0, 45], "scale": 0.3}
//! ]}
//! ```
//!
//! `translate` (mesh units), `rotate` (degrees about X, then Y, then Z, about the mesh's box
//! centre) and `scale` (about that centre) default to none. A mesh named by several instances
//! is read once. Unknown keys are errors (a misspelt `scal` must not silently mean 1).

use crate::collide::placement::Placement;
use glam::Vec3;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A parsed scene file: the distinct mesh files in first-named order and the instances.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFile {
    /// Mesh files, resolved against the scene file's folder.
    pub meshes: Vec<PathBuf>,
    /// Each instance: its mesh (an index into `meshes`) and placement, in file order.
    pub instances: Vec<(u32, Placement)>,
}

/// What is wrong with a scene file: the key's path (`instances[2].scale`; empty for the whole
/// file) and the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{problem}", if key.is_empty() { String::new() } else { format!("{key}: ") })]
pub struct SceneError {
    /// Where in the file, as a path of keys and indices.
    pub key: String,
    /// What is wrong there.
    pub problem: String,
}

fn err(key: impl Into<String>, problem: impl Into<String>) -> SceneError {
    SceneError { key: key.into(), problem: problem.into() }
}

/// Whether `path` names a scene file (by its `.json` extension) rather than a mesh.
pub fn is_scene_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

impl SceneFile {
    /// Parses a scene file's text; mesh paths are resolved against `dir`.
    pub fn parse(text: &str, dir: &Path) -> Result<SceneFile, SceneError> {
        let root: Value = serde_json::from_str(text)
            .map_err(|e| err("", format!("not valid JSON (line {}, column {}): {e}", e.line(), e.column())))?;
        let Value::Object(root) = root else { return Err(err("", "expected a JSON object with \"instances\"")) };
        if let Some(k) = root.keys().find(|k| *k != "instances") {
            return Err(err(k.clone(), "unknown key (a scene has \"instances\")"));
        }
        let list = match root.get("instances") {
            Some(Value::Array(a)) if !a.is_empty() => a,
            Some(Value::Array(_)) => return Err(err("instances", "no instances")),
            Some(_) => return Err(err("instances", "expected an array of instances")),
            None => return Err(err("instances", "missing")),
        };
        let mut out = SceneFile { meshes: Vec::new(), instances: Vec::with_capacity(list.len()) };
        for (i, v) in list.iter().enumerate() {
            let at = |k: &str| if k.is_empty() { format!("instances[{i}]") } else { format!("instances[{i}].{k}") };
            let Value::Object(o) = v else { return Err(err(at(""), "expected an object with \"mesh\"")) };
            if let Some(k) = o.keys().find(|k| !["mesh", "translate", "rotate", "scale"].contains(&k.as_str())) {
                return Err(err(at(k), "unknown key (an instance has mesh, translate, rotate, scale)"));
            }
            let mesh = match o.get("mesh") {
                Some(Value::String(s)) if !s.is_empty() => dir.join(s),
                Some(_) => return Err(err(at("mesh"), "expected a mesh file's path")),
                None => return Err(err(at("mesh"), "missing")),
            };
            let triple = |k: &str| -> Result<Vec3, SceneError> {
                match o.get(k) {
                    None => Ok(Vec3::ZERO),
                    Some(Value::Array(a)) if a.len() == 3 => {
                        let mut v = [0.0f32; 3];
                        for (c, x) in a.iter().enumerate() {
                            v[c] = x.as_f64().map(|x| x as f32).filter(|x| x.is_finite()).ok_or_else(|| {
                                err(format!("{}[{c}]", at(k)), format!("expected a finite number, got {x}"))
                            })?;
                        }
                        Ok(Vec3::from_array(v))
                    }
                    Some(x) => Err(err(at(k), format!("expected three numbers [x, y, z], got {x}"))),
                }
            };
            let scale = match o.get("scale") {
                None => 1.0,
                Some(x) => x
                    .as_f64()
                    .map(|x| x as f32)
                    .ok_or_else(|| err(at("scale"), format!("expected a number, got {x}")))?,
            };
            let placement = Placement::checked(scale, triple("rotate")?, triple("translate")?)
                .map_err(|e| err(at(e.field), e.problem))?;
            let m = match out.meshes.iter().position(|p| *p == mesh) {
                Some(m) => m,
                None => {
                    out.meshes.push(mesh);
                    out.meshes.len() - 1
                }
            };
            out.instances.push((m as u32, placement));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instances_share_meshes_and_default_their_placement() {
        let s = SceneFile::parse(
            r#"{"instances": [{"mesh": "a.obj"}, {"mesh": "b.off", "scale": 2, "translate": [1, -2, 0.5]},
                              {"mesh": "a.obj", "rotate": [0, 0, 90]}]}"#,
            Path::new("/d"),
        )
        .unwrap();
        assert_eq!(s.meshes, vec![PathBuf::from("/d/a.obj"), PathBuf::from("/d/b.off")]);
        assert_eq!(s.instances[0], (0, Placement::default()));
        assert_eq!(s.instances[1].1.scale, 2.0);
        assert_eq!(s.instances[1].1.translation, Vec3::new(1.0, -2.0, 0.5));
        assert_eq!(s.instances[2].0, 0);
    }

    #[test]
    fn errors_name_the_key() {
        let cases = [
            ("[1, 2]", "", "JSON object"),
            ("{\"instance\": []}", "instance", "unknown key"),
            ("{\"instances\": []}", "instances", "no instances"),
            ("{\"instances\": [{\"mesh\": \"a.obj\", \"scal\": 2}]}", "instances[0].scal", "unknown key"),
            ("{\"instances\": [{\"translate\": [0, 0, 0]}]}", "instances[0].mesh", "missing"),
            (
                "{\"instances\": [{\"mesh\": \"a\"}, {\"mesh\": \"a\", \"scale\": -1}]}",
                "instances[1].scale",
                "positive",
            ),
            ("{\"instances\": [{\"mesh\": \"a\", \"rotate\": [0, \"x\", 0]}]}", "instances[0].rotate[1]", "finite"),
            ("{\"instances\": [{\"mesh\": \"a\", \"translate\": [0, 0]}]}", "instances[0].translate", "three"),
            ("{\"instances\": [{\"mesh\": \"a\"", "", "line 1"),
        ];
        for (text, key, problem) in cases {
            let e = SceneFile::parse(text, Path::new(".")).unwrap_err();
            assert_eq!(e.key, key, "{text}: {e}");
            assert!(e.to_string().contains(problem), "{text}: {e}");
        }
    }
}
