use serde::Deserialize;
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct R { a: f64, robot: Rb, #[serde(default)] obstacles: Vec<Ob> }
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Rb { radius: f64, mean: Vec<f64> }
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Ob { std: f64 }
fn show(s: &str) {
    match toml::from_str::<R>(s) {
        Ok(v) => println!("OK {v:?}"),
        Err(e) => { let sp = e.span(); println!("msg={:?} span={:?} text={:?}", e.message(), sp, sp.clone().map(|r| &s[r])); }
    }
}
fn main() {
    show("a = 1\n[robot]\nradius = 1\nmean = [1, 2]\ncolour = 3\n");
    show("a = 1\n[robot]\nradius = \"x\"\nmean = [1, 2]\n");
    show("a = 1\n[robot]\nmean = [1, 2]\n");
    show("a = 1\n[robot]\nradius = 1\nmean = [1, \"b\"]\n");
    show("a = 1\n[robot]\nradius = 1\nmean = [1, 2]\n[[obstacles]]\nstd = 1\n[[obstacles]]\nstd = true\n");
    show("a = 1\n[robot]\nradius = 1\nmean = [1, 2]\n[[obstacles]]\nstd = 1\n[[obstacles]]\n");
    show("a = 1\n[robot]\nradius = 1\nmean = [1, 2]\n[[obstacles]]\nstd = 1\n[[obstacles]]\nstd = 1\nfoo = 2\n");
    show("a = nan\n[robot]\nradius = 1\nmean = [1, 2]\n");
    show("a = 1\nrobot = { radius = 1 }\n");
    show("a = 1\n");
    show("a = [1\n");
    show("a = 1\na = 2\n");
    match toml::de::DeTable::parse("a = 1\n[robot]\nradius = 1\nmean = [1, 2]\n[[obstacles]]\nstd = 1\n") { Ok(t) => { for (k, v) in t.get_ref().iter() { println!("{:?} {:?} {:?}", k.get_ref(), k.span(), v.span()); } } Err(e) => println!("{e}") }
}
