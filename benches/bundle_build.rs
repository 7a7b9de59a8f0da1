//! Full bundle build: every module of the built-in presets (both normal sources, both depth
//! precisions, both stages) to every target of its stage, naga validation and reflection checks
//! included; plus the whole valid key space of both stages. Run with
//! `cargo bench --bench bundle_build`.

use assao_compiler::{bundle, Bundle, BundleInputs, TemplateSet};
use assao_model::{PassKey, Stage};
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let inputs = BundleInputs::builtin().expect("built-in inputs");
    let modules = inputs.modules().len();
    let mut group = c.benchmark_group("bundle");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    group.bench_function(
        format!("default bundle ({modules} modules, compute and fragment)"),
        |b| b.iter(|| Bundle::build(&inputs, &|| {}).expect("build")),
    );
    group.bench_function("template registration (parse all templates once)", |b| {
        b.iter(|| TemplateSet::embedded().expect("templates"))
    });
    let keys: Vec<PassKey> = Stage::ALL
        .iter()
        .flat_map(|&s| PassKey::all_in(s))
        .collect();
    let templates = TemplateSet::embedded().expect("templates");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function(
        format!("every valid key ({} modules, both stages)", keys.len()),
        |b| b.iter(|| bundle::compile_all(&templates, &keys, &|| {}).expect("compile")),
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
