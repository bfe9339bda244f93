//! JUnit XML, the one report format every CI dashboard reads.

/// One test case: name, seconds, and the failure message if it failed.
pub struct Case {
    pub name: String,
    pub seconds: f64,
    pub failure: Option<String>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

pub fn to_xml(suite: &str, cases: &[Case]) -> String {
    let failures = cases.iter().filter(|c| c.failure.is_some()).count();
    let total: f64 = cases.iter().map(|c| c.seconds).sum();
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" time=\"{total:.3}\">\n",
        esc(suite),
        cases.len()
    );
    for c in cases {
        s.push_str(&format!(
            "  <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\"",
            esc(suite),
            esc(&c.name),
            c.seconds
        ));
        match &c.failure {
            Some(m) => s.push_str(&format!(">\n    <failure message=\"{}\"/>\n  </testcase>\n", esc(m))),
            None => s.push_str("/>\n"),
        }
    }
    s.push_str("</testsuite>\n");
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn escapes_and_counts() {
        let x = super::to_xml(
            "cosim",
            &[
                super::Case { name: "a".into(), seconds: 1.0, failure: None },
                super::Case { name: "b<".into(), seconds: 0.5, failure: Some("x & y".into()) },
            ],
        );
        assert!(x.contains("tests=\"2\" failures=\"1\""));
        assert!(x.contains("b&lt;") && x.contains("x &amp; y"));
    }
}
