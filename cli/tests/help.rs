//! The help as a reference: defaults shown, shell completions and a manual page generated
//! from the same definition as the parser.

mod common;
use common::*;

#[test]
fn run_help_shows_the_defaults() {
    let out = haptic(&["run", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for shown in [
        "(> 0) [default: 1.5; with --device: 10 N·s/m]",
        "(integer >= 1) [default: 50]",
        "[default: wave]",
        "Duration, s [default: 5]",
    ] {
        assert!(help.contains(shown), "{shown:?} not in:\n{help}");
    }
}

#[test]
fn completions_for_every_shell_know_every_subcommand() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = haptic(&["completions", shell]);
        assert!(out.status.success(), "{shell}: {}", String::from_utf8_lossy(&out.stderr));
        let script = String::from_utf8_lossy(&out.stdout);
        for sub in ["run", "inspect", "serve-ve", "device", "scattering", "rendering", "completions", "man"] {
            assert!(script.contains(sub), "{shell}: no {sub}");
        }
        // the flags too, and (where the shell completes values) the values they take
        assert!(script.contains("drift-compensation"), "{shell}");
        if matches!(shell, "bash" | "zsh" | "fish") {
            assert!(script.contains("single-rate"), "{shell}");
        }
    }
    assert_bad_input(&["completions", "tcsh"], "invalid value 'tcsh'");
}

#[test]
fn the_manual_page_has_a_page_for_haptic_and_each_subcommand() {
    let out = haptic(&["man"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let page = String::from_utf8_lossy(&out.stdout);
    assert!(page.starts_with(".ie"), "roff: {}", &page[..page.len().min(80)]);
    for title in ["haptic 1", "haptic-run 1", "haptic-sweep 1", "haptic-device 1", "haptic-man 1"] {
        assert!(page.contains(&format!(".TH {title}")), "no page {title}");
    }
    assert!(page.contains("default: 1.5"), "the defaults are in the page too");
    // every page one names exists (the nested subcommands' too), and no `help` pseudo-command
    let titles: Vec<&str> = page.lines().filter_map(|l| l.strip_prefix(".TH ")?.split(' ').next()).collect();
    for named in page.lines().filter_map(|l| l.strip_suffix("(1)")) {
        let named = named.replace("\\-", "-");
        assert!(titles.contains(&named.as_str()), "{named}(1) is named, and the pages are {titles:?}");
    }
    for nested in ["haptic-analyze-scattering", "haptic-sweep-shootout"] {
        assert!(titles.contains(&nested), "no page {nested}: {titles:?}");
    }
    assert!(!titles.iter().any(|t| t.ends_with("-help")), "{titles:?}");
    // a page's synopsis is the command as one types it
    assert!(page.contains("\\fBhaptic analyze scattering\\fR"), "the synopsis of haptic-analyze-scattering");
}
