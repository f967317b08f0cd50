//! Swizzles: `p.xzy`, `c.rgb`, `uv.st`. One to four letters, all from one of the three sets.

/// The three letter sets, each naming components 0 to 3.
const SETS: [&str; 3] = ["xyzw", "rgba", "stpq"];

/// Component indices of a swizzle (`xyy` is `[0, 1, 1]`), or `None` when `name` is no
/// swizzle of a vector of `len` components (`z` of a `vec2`, mixed sets as in `xg`).
pub fn indices(name: &str, len: usize) -> Option<Vec<usize>> {
    if name.is_empty() || name.len() > 4 {
        return None;
    }
    let first = name.chars().next()?;
    let set = SETS.iter().find(|s| s.contains(first))?;
    name.chars()
        .map(|c| set.find(c).filter(|&i| i < len))
        .collect()
}

/// The one component a one-letter swizzle names (`y`, `g` and `t` are 1), or `None` for a
/// name of another length or no swizzle.
pub fn component(name: &str) -> Option<usize> {
    match indices(name, 4)?.as_slice() {
        [c] => Some(*c),
        _ => None,
    }
}

/// Whether `name` is a swizzle of some vector (of four components at most).
pub fn is_swizzle(name: &str) -> bool {
    indices(name, 4).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swizzles_are_checked_against_size_and_one_set() {
        assert_eq!(indices("xyy", 2), Some(vec![0, 1, 1]));
        assert_eq!(indices("z", 2), None);
        assert_eq!(indices("rgb", 4), Some(vec![0, 1, 2]));
        assert_eq!(indices("xg", 4), None);
        assert_eq!(indices("stpq", 4), Some(vec![0, 1, 2, 3]));
        assert_eq!(component("g"), Some(1));
        assert_eq!(component("p"), Some(2));
        assert_eq!(component("xy"), None);
        assert_eq!(component("u"), None);
        assert!(
            is_swizzle("wzyx") && !is_swizzle("xyzwx") && !is_swizzle("") && !is_swizzle("length")
        );
    }
}
