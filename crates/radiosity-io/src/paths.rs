//! Paths that scene files write to name other files, and the one rule for how far they
//! may reach.
//!
//! **The root** is the folder of the scene file the user named (for a `.toml` scene, the
//! TOML's folder, also for the meshes it lists and the files those name in turn). A
//! reference is written in some file of the scene, relative to that file's folder; it is
//! resolved lexically here ([`resolve`]): joined to the folder, `.` dropped, `a/..`
//! cancelled, `/` and `\` both taken as separators. It may not end outside the root: an
//! absolute path, a drive letter (`C:`) or a `..` that climbs above the root is refused
//! unless the user allows it (`--allow-outside-paths`). What the loaders hand to their
//! `read` callbacks is the resolved path, relative to the root.
//!
//! This is the text only: a symbolic link inside the root that points outside it is the
//! file system's business, checked by the caller that reads the files (the CLI).

use crate::messages::show;

/// What a refusal tells the user to do about it.
const HINT: &str = "pass --allow-outside-paths to allow it";

/// Whether `path` is absolute: it starts with `/` or `\`, or with a drive letter (`C:`).
pub fn is_absolute(path: &str) -> bool {
    path.starts_with(['/', '\\']) || drive_letter(path)
}

fn drive_letter(path: &str) -> bool {
    let b = path.as_bytes();
    b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':'
}

/// The folder part of a path, separated by `/` or `\` (`a/b/c.xml` → `a/b`; `c.xml` →
/// the empty string).
pub fn parent_dir(path: &str) -> &str {
    match path.rfind(['/', '\\']) {
        Some(i) => &path[..i],
        None => "",
    }
}

/// Resolve `reference`, written in a file whose folder is `dir` (relative to the root,
/// as this function returns paths; empty for the root itself), to a normalised path
/// relative to the root, `/`-separated.
///
/// `a/../b` is accepted where it stays inside the root. Absolute paths, drive letters and
/// paths that climb above the root through `..` are refused unless `allow_outside`; then
/// they are normalised too (a path above the root keeps its leading `..`, an absolute one
/// its leading `/` or drive).
///
/// # Errors
///
/// A message saying what is wrong with the reference (it names the reference, quoted):
/// empty, a NUL byte, a folder rather than a file, or outside the root without
/// `allow_outside`.
pub fn resolve(dir: &str, reference: &str, allow_outside: bool) -> Result<String, String> {
    if reference.trim().is_empty() {
        return Err("the file name is empty".to_owned());
    }
    if reference.contains('\0') {
        return Err(format!(
            "{} holds a NUL byte, which no file name may",
            show(reference)
        ));
    }
    if is_absolute(reference) && !allow_outside {
        return Err(format!(
            "{} is outside the scene's folder: it is an absolute path ({HINT})",
            show(reference)
        ));
    }
    // The text to normalise: the reference alone when it is absolute, else joined to the
    // folder (which is absolute itself only when the user allowed outside paths).
    let full = if is_absolute(reference) || dir.is_empty() {
        reference.to_owned()
    } else {
        format!("{dir}/{reference}")
    };
    let (prefix, rest) = if drive_letter(&full) {
        (format!("{}/", &full[..2]), &full[2..])
    } else if full.starts_with(['/', '\\']) {
        ("/".to_owned(), full.as_str())
    } else {
        (String::new(), full.as_str())
    };
    let mut parts: Vec<&str> = Vec::new();
    for part in rest.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => {
                if parts.last().is_some_and(|p| *p != "..") {
                    parts.pop();
                } else if !prefix.is_empty() {
                    // Above the top of an absolute path is the top itself.
                } else if allow_outside {
                    parts.push("..");
                } else {
                    return Err(format!(
                        "{} is outside the scene's folder: it climbs above it through '..' \
                         ({HINT})",
                        show(reference)
                    ));
                }
            }
            p => parts.push(p),
        }
    }
    match parts.last() {
        _ if reference.ends_with(['/', '\\']) => {
            Err(format!("{} names a folder, not a file", show(reference)))
        }
        None | Some(&"..") => Err(format!("{} names a folder, not a file", show(reference))),
        Some(_) => Ok(format!("{prefix}{}", parts.join("/"))),
    }
}

/// How a root-relative `path` (as [`resolve`] returns it) is named in messages: joined to
/// the root as the user sees it, which is the folder of `file` (the referencing file as it
/// is named in messages) less its own folder `dir` relative to the root. An absolute
/// `path`, or one from a file whose folder is itself absolute, is shown as it is.
pub fn display_name(file: &str, dir: &str, path: &str) -> String {
    if is_absolute(path) || is_absolute(dir) {
        return path.to_owned();
    }
    let mut root = std::path::Path::new(file)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    for _ in dir
        .split(['/', '\\'])
        .filter(|p| !p.is_empty() && *p != ".")
    {
        root = root.parent().unwrap_or(std::path::Path::new(""));
    }
    if root.as_os_str().is_empty() {
        path.to_owned()
    } else {
        root.join(path).to_string_lossy().into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// References that stay inside the root resolve to their normalised root-relative
    /// path, from the root and from a subfolder, whichever separator they use.
    #[test]
    fn references_inside_the_root_are_normalised() {
        assert_eq!(resolve("", "room.obj", false).unwrap(), "room.obj");
        assert_eq!(
            resolve("", "./meshes//a.obj", false).unwrap(),
            "meshes/a.obj"
        );
        assert_eq!(resolve("", "a/../b.mtl", false).unwrap(), "b.mtl");
        assert_eq!(resolve("meshes", "a.mtl", false).unwrap(), "meshes/a.mtl");
        // From a subfolder, '..' back to the root is still inside.
        assert_eq!(resolve("meshes", "../a.mtl", false).unwrap(), "a.mtl");
        assert_eq!(
            resolve("a/b", "..\\c\\.\\d.png", false).unwrap(),
            "a/c/d.png"
        );
        // Names that only look like '..' are names.
        assert_eq!(resolve("", "..a/b..", false).unwrap(), "..a/b..");
    }

    /// Leaving the root through '..', an absolute path and a drive letter are refused
    /// with a message naming the reference and the flag, and allowed with the flag.
    #[test]
    fn references_outside_the_root_need_the_flag() {
        for (dir, reference, why) in [
            ("", "../x.obj", "'..'"),
            ("", "a/../../x.obj", "'..'"),
            ("meshes", "../../x.mtl", "'..'"),
            ("", "/abs/x.obj", "absolute"),
            ("", "\\\\server\\x.obj", "absolute"),
            ("", "C:\\x", "absolute"),
            ("meshes", "c:/x.png", "absolute"),
        ] {
            let e = resolve(dir, reference, false).unwrap_err();
            assert!(e.contains("outside the scene's folder"), "{reference}: {e}");
            assert!(e.contains(why), "{reference}: {e}");
            assert!(e.contains("--allow-outside-paths"), "{reference}: {e}");
            assert!(e.contains(&show(reference)), "{reference}: {e}");
        }
        assert_eq!(resolve("", "../x.obj", true).unwrap(), "../x.obj");
        assert_eq!(resolve("", "a/../../x.obj", true).unwrap(), "../x.obj");
        assert_eq!(resolve("m", "../../x.mtl", true).unwrap(), "../x.mtl");
        assert_eq!(
            resolve("", "/abs/./y/../x.obj", true).unwrap(),
            "/abs/x.obj"
        );
        assert_eq!(resolve("", "/../x.obj", true).unwrap(), "/x.obj");
        assert_eq!(resolve("", "C:\\x", true).unwrap(), "C:/x");
        // A folder outside the root, allowed, carries on.
        assert_eq!(resolve("../m", "a.mtl", true).unwrap(), "../m/a.mtl");
        assert_eq!(resolve("/abs/m", "../a.mtl", true).unwrap(), "/abs/a.mtl");
    }

    /// An empty reference, one with a NUL byte, and one naming a folder are errors, with
    /// or without the flag.
    #[test]
    fn empty_and_folder_references_are_errors() {
        for allow in [false, true] {
            assert!(resolve("", "", allow).unwrap_err().contains("empty"));
            assert!(resolve("m", "  ", allow).unwrap_err().contains("empty"));
            assert!(resolve("", "a\0b", allow).unwrap_err().contains("NUL"));
            for folder in [".", "a/..", "a/", "./"] {
                let e = resolve("", folder, allow).unwrap_err();
                assert!(e.contains("names a folder"), "{folder}: {e}");
            }
        }
        assert!(resolve("", "..", true)
            .unwrap_err()
            .contains("names a folder"));
    }

    /// Resolved paths are shown joined to the root as the user named it, whatever folder
    /// the referencing file is in.
    #[test]
    fn display_names_join_the_root_as_the_user_sees_it() {
        assert_eq!(display_name("scene.obj", "", "a.mtl"), "a.mtl");
        assert_eq!(display_name("scenes/x.obj", "", "a.mtl"), "scenes/a.mtl");
        assert_eq!(
            display_name("scenes/meshes/x.obj", "meshes", "a.mtl"),
            "scenes/a.mtl"
        );
        assert_eq!(
            display_name("scenes/../up/x.obj", "../up", "../up/a.mtl"),
            "scenes/../up/a.mtl"
        );
        assert_eq!(display_name("meshes/x.obj", "meshes", "a.mtl"), "a.mtl");
        assert_eq!(display_name("x.obj", "", "/abs/a.mtl"), "/abs/a.mtl");
        assert_eq!(
            display_name("/abs/x.obj", "/abs", "/abs/a.mtl"),
            "/abs/a.mtl"
        );
        assert_eq!(parent_dir("a/b\\c.xml"), "a/b");
        assert_eq!(parent_dir("c.xml"), "");
        assert!(is_absolute("/a") && is_absolute("\\a") && is_absolute("D:a"));
        assert!(!is_absolute("a/b") && !is_absolute("1:a"));
    }
}
