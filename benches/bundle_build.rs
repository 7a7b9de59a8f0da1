//! Full bundle build: every module of the built-in presets (both normal sources, both depth
//! precisions) to every target, naga validation and reflection checks included; plus the whole
//! valid key space. Run with `cargo bench --bench bundle_build`.

use assao_compiler::{bundle, Bundle, BundleInputs, TemplateSet};
use assao_model::PassKey;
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
        format!("default bundle ({modules} modules x 9 targets)"),
        |b| b.iter(|| Bundle::build(&inputs, &|| {}).expect("build")),
    );
    group.bench_function("template registration (parse all templates once)", |b| {
        b.iter(|| TemplateSet::embedded().expect("templates"))
    });
    let keys = PassKey::all();
    let templates = TemplateSet::embedded().expect("templates");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    group.bench_function(
        format!("every valid key ({} modules x 9 targets)", keys.len()),
        |b| b.iter(|| bundle::compile_all(&templates, &keys, &|| {}).expect("compile")),
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
