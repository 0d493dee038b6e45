//! JUnit XML reports of simulation runs (`hdl-sim --junit`, `dpi --junit`),
//! the format CI systems (GitLab, Jenkins, GitHub test reporters) read.

use crate::VectorError;
use std::path::Path;

/// One test case of a report.
#[derive(Debug, Clone)]
pub struct Case {
    /// Group (`classname`): e.g. the simulator.
    pub class: String,
    /// The case's name: e.g. the vector set.
    pub name: String,
    /// Seconds it took.
    pub seconds: f64,
    /// `None` when it passed; the failure message otherwise.
    pub failure: Option<String>,
}

fn esc(s: &str) -> String {
    s.chars()
        .filter(|c| *c == '\n' || *c == '\t' || !c.is_control())
        .collect::<String>()
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The report's text: one `testsuite` named `suite`.
pub fn render(suite: &str, cases: &[Case]) -> String {
    let failures = cases.iter().filter(|c| c.failure.is_some()).count();
    let total: f64 = cases.iter().map(|c| c.seconds).sum();
    let mut t = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    t += &format!(
        "<testsuites tests=\"{}\" failures=\"{failures}\" time=\"{total:.3}\">\n  <testsuite name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" time=\"{total:.3}\">\n",
        cases.len(),
        esc(suite),
        cases.len()
    );
    for c in cases {
        t += &format!(
            "    <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\"",
            esc(&c.class),
            esc(&c.name),
            c.seconds
        );
        match &c.failure {
            None => t += "/>\n",
            Some(m) => {
                let first = m.lines().next().unwrap_or("failed");
                t += &format!(
                    ">\n      <failure message=\"{}\">{}</failure>\n    </testcase>\n",
                    esc(first),
                    esc(m)
                );
            }
        }
    }
    t += "  </testsuite>\n</testsuites>\n";
    t
}

/// Write the report to `path` (atomically: complete or not at all).
pub fn write(path: &Path, suite: &str, cases: &[Case]) -> Result<(), VectorError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| VectorError::Layout(format!("{}: not a file name", path.display())))?;
    std::fs::create_dir_all(dir).map_err(|e| VectorError::io(dir, e))?;
    crate::manifest::write_all_atomic(dir, &[(name.to_string(), render(suite, cases))])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_counts_and_escapes() {
        let cases = vec![
            Case {
                class: "icarus".into(),
                name: "trilin".into(),
                seconds: 1.5,
                failure: None,
            },
            Case {
                class: "verilator".into(),
                name: "a<b".into(),
                seconds: 0.5,
                failure: Some("MISMATCH \"x\" & y\nmore".into()),
            },
        ];
        let t = render("hdl-sim", &cases);
        assert!(t.contains("tests=\"2\" failures=\"1\""), "{t}");
        assert!(t.contains("name=\"a&lt;b\""));
        assert!(t.contains("message=\"MISMATCH &quot;x&quot; &amp; y\""));
        assert_eq!(t.matches("<testcase").count(), 2);
    }
}
