//! What every reader of a user's file shares: bounded reading, bounded XML, range checks and
//! numbers printed so that a person can read them (1e308, not 309 digits).
//!
//! ViSP, roxmltree and the allocator all fail badly on absurd input (a segfault, a stack
//! overflow, a 24 PB allocation); the readers check here first and name the field at fault.

use std::io::Read;
use std::ops::RangeInclusive;
use std::path::Path;

/// Largest text file the program reads (models, camera and tracker XML, pose files): the
/// biggest real one is a few hundred kilobytes.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// Largest XML document, bytes: ViSP's camera and tracker files are a few kilobytes.
pub const MAX_XML_BYTES: usize = 1 << 20;

/// Deepest element nesting accepted in an XML file (ViSP's files nest 4 levels).
pub const MAX_XML_DEPTH: usize = 64;

/// Most nodes roxmltree may build for one document.
const MAX_XML_NODES: u32 = 100_000;

/// Reads a text file of at most `MAX_TEXT_BYTES`; a bigger one is an error, not an allocation.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    let file = std::fs::File::open(path)?;
    let mut text = String::new();
    file.take(MAX_TEXT_BYTES + 1).read_to_string(&mut text)?;
    if text.len() as u64 > MAX_TEXT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} MiB", MAX_TEXT_BYTES >> 20),
        ));
    }
    Ok(text)
}

/// The kinds of TOML file `cservo` reads, told apart by their top-level keys: a file of one
/// kind given where another is wanted is named as what it is, not by the first key the other
/// kind does not know.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TomlKind {
    /// `[robot]`, `[object]`, cameras: `--scenario` of `landmark`, `world =` of an experiment.
    World,
    /// `world = "…"` and the laws' settings: `--scenario` of experiment, compare, campaign, bench.
    Experiment,
    /// `start`, `goal`, walls (or `[weight_curve]`): `cservo toy`.
    Toy,
    /// `[tag]`, `[dots]`: `--target` of `landmark`.
    Target,
}

impl TomlKind {
    fn describe(self) -> &'static str {
        match self {
            TomlKind::World => "a world file ([robot], [object], the cameras; as data/scenarios/world_default.toml)",
            TomlKind::Experiment => {
                "an experiment file (world = \"…\" and the laws' settings; as data/scenarios/experiment_default.toml)"
            }
            TomlKind::Toy => "a toy scenario (start, goal, walls; as data/scenarios/toy_fig5.toml)",
            TomlKind::Target => "a landmark target file ([tag], [dots]; as data/targets/paper_landmark.toml)",
        }
    }

    /// The kind of a TOML text, when its keys tell.
    pub fn of(text: &str) -> Option<TomlKind> {
        let table: toml::Table = toml::from_str(text).ok()?;
        let has = |key: &str| table.contains_key(key);
        if has("robot") && has("object") {
            Some(TomlKind::World)
        } else if has("world") {
            Some(TomlKind::Experiment)
        } else if has("weight_curve") || (has("start") && has("goal")) {
            Some(TomlKind::Toy)
        } else if has("tag") || has("dots") {
            Some(TomlKind::Target)
        } else {
            None
        }
    }

    /// The message for a parse error of `text` read as `self`: what was wanted and what was
    /// given, when the text is another kind; else the parser's `message`.
    pub fn explain(self, text: &str, message: impl std::fmt::Display) -> String {
        match TomlKind::of(text) {
            Some(given) if given != self => format!("this is {}, not {}", given.describe(), self.describe()),
            _ => message.to_string(),
        }
    }
}

/// A number as a person reads it: plain when moderate, in scientific notation when huge or tiny.
pub fn readable(value: f64) -> String {
    let size = value.abs();
    if value.is_finite() && size != 0.0 && !(1e-4..1e6).contains(&size) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

/// `value` when finite and in `range`, else a message naming `what` and the range.
pub fn in_range(what: &str, value: f64, range: RangeInclusive<f64>) -> Result<f64, String> {
    if value.is_finite() && range.contains(&value) {
        Ok(value)
    } else {
        Err(format!(
            "{what} = {} is outside the allowed range [{}, {}]",
            readable(value),
            readable(*range.start()),
            readable(*range.end())
        ))
    }
}

/// A whole number in `range` from a text field; the message names `what`, the text and the range.
pub fn whole_in_range(what: &str, text: &str, range: RangeInclusive<u64>) -> Result<u64, String> {
    let trimmed = text.trim();
    let value = trimmed.parse::<u64>().ok().or_else(|| {
        trimmed.parse::<f64>().ok().filter(|v| v.fract() == 0.0 && *v >= 0.0 && *v < 1.8e19).map(|v| v as u64)
    });
    match value {
        Some(v) if range.contains(&v) => Ok(v),
        Some(v) => Err(format!("{what} = {v} is outside the allowed range {}..={}", range.start(), range.end())),
        None => {
            Err(format!("{what} = `{}` is not a whole number ({}..={})", shorten(trimmed), range.start(), range.end()))
        }
    }
}

/// The numbers of a comma-separated option value (`0.2,40`), each one `accept`ed; `None` when
/// one does not parse or is refused. The caller checks how many there are.
pub fn comma_separated<T: std::str::FromStr>(text: &str, accept: impl Fn(&T) -> bool) -> Option<Vec<T>> {
    text.split(',').map(|s| s.trim().parse::<T>().ok().filter(&accept)).collect()
}

/// At most 40 characters of a user's text, for messages.
pub fn shorten(text: &str) -> String {
    const KEEP: usize = 40;
    if text.chars().count() <= KEEP {
        text.to_owned()
    } else {
        format!("{}…", text.chars().take(KEEP).collect::<String>())
    }
}

/// Parses an XML document after checking its size and nesting depth, which roxmltree does not
/// bound (a file nested 20000 deep overflows the stack).
pub fn parse_xml(text: &str) -> Result<roxmltree::Document<'_>, String> {
    if text.len() > MAX_XML_BYTES {
        return Err(format!("{} bytes, more than the {} an XML file may have", text.len(), MAX_XML_BYTES));
    }
    let depth = xml_depth(text);
    if depth > MAX_XML_DEPTH {
        return Err(format!("elements nested {depth} deep, more than the {MAX_XML_DEPTH} allowed"));
    }
    let options = roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: MAX_XML_NODES };
    roxmltree::Document::parse_with_options(text, options).map_err(|e| e.to_string())
}

/// Deepest element nesting of an XML text, counted on its tags alone (comments, CDATA,
/// declarations and quoted attribute values skipped). Stops counting once past the limit.
fn xml_depth(text: &str) -> usize {
    let bytes = text.as_bytes();
    let (mut depth, mut deepest, mut i) = (0usize, 0usize, 0usize);
    let skip_to = |from: usize, end: &str| text[from..].find(end).map_or(bytes.len(), |k| from + k + end.len());
    while let Some(offset) = text[i..].find('<') {
        let start = i + offset;
        let rest = &text[start..];
        if rest.starts_with("<!--") {
            i = skip_to(start, "-->");
        } else if rest.starts_with("<![CDATA[") {
            i = skip_to(start, "]]>");
        } else if rest.starts_with("<?") {
            i = skip_to(start, "?>");
        } else if rest.starts_with("<!") {
            i = skip_to(start, ">");
        } else {
            // Find the end of the tag outside quotes.
            let mut k = start + 1;
            let mut quote = None;
            while k < bytes.len() {
                match (quote, bytes[k]) {
                    (None, b'"' | b'\'') => quote = Some(bytes[k]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                k += 1;
            }
            if rest.starts_with("</") {
                depth = depth.saturating_sub(1);
            } else if !(k > start + 1 && bytes[k - 1] == b'/') {
                depth += 1;
                deepest = deepest.max(depth);
                if deepest > MAX_XML_DEPTH {
                    return deepest;
                }
            }
            i = (k + 1).min(bytes.len());
        }
        if i >= bytes.len() {
            break;
        }
    }
    deepest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_counts_elements_only() {
        assert_eq!(xml_depth("<?xml version=\"1.0\"?><a><b x='>'/><c><!-- <d> --><e></e></c></a>"), 3);
        assert_eq!(xml_depth("<a><![CDATA[<b><c>]]></a>"), 1);
        let deep = "<a>".repeat(20_000);
        assert!(xml_depth(&deep) > MAX_XML_DEPTH);
        assert!(parse_xml(&deep).is_err_and(|m| m.contains("nested")));
    }

    #[test]
    fn numbers_are_readable() {
        assert_eq!(readable(1e308), "1e308");
        assert_eq!(readable(547.5), "547.5");
        assert_eq!(readable(1e-300), "1e-300");
        assert!(in_range("px", 1e308, 1.0..=1e6).is_err_and(|m| m.contains("1e308") && m.contains("1e6")));
        assert!(whole_in_range("n", "1e18", 0..=10).is_err_and(|m| m.contains("1000000000000000000")));
        assert!(whole_in_range("n", "abc", 0..=10).is_err_and(|m| m.contains("abc")));
        assert_eq!(whole_in_range("n", " 7 ", 0..=10).ok(), Some(7));
    }
}
