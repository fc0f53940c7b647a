//! The short names of the paper's manipulation primitives, by taxonomy number, for tables and
//! figures (`docs/taxonomy.md` gives each with the paper's words; only the numbers the paper's
//! text names are here).

/// The short name of taxonomy primitive `n`: `14` is `contact-push`. `None` for a number the
/// paper's text does not name.
pub fn taxonomy_name(n: u32) -> Option<&'static str> {
    Some(match n {
        2 => "approach",
        3 => "release",
        5 => "contact",
        9 => "grasp",
        10 => "move-above",
        11 => "move",
        13 => "contact-objects",
        14 => "contact-push",
        15 => "pull",
        16 => "slide",
        _ => return None,
    })
}

/// `14 contact-push`, or `2,10 approach, move-above`, or the bare numbers when unnamed.
pub fn taxonomy_label(numbers: &[u32]) -> String {
    let nums: Vec<String> = numbers.iter().map(u32::to_string).collect();
    let names: Vec<&str> = numbers.iter().filter_map(|&n| taxonomy_name(n)).collect();
    if names.is_empty() {
        nums.join(",")
    } else {
        format!("{} {}", nums.join(","), names.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_the_numbers() {
        assert_eq!(taxonomy_label(&[14]), "14 contact-push");
        assert_eq!(taxonomy_label(&[16]), "16 slide");
        assert_eq!(taxonomy_label(&[99]), "99");
        assert_eq!(taxonomy_label(&[]), "");
    }
}
