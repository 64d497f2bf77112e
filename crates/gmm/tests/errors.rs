//! Bad inputs give errors (never panics), with the offending values in them.

use kinedec_gmm::{
    CovarianceType, Gmm, GmmError, GmmParams, SelectionCriterion, select_components,
};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(1)
}

fn ok_data() -> Vec<f64> {
    (0..60).map(|i| ((i * 37) % 11) as f64 * 0.1).collect()
}

#[test]
fn bad_fit_inputs() {
    let data = ok_data();
    let fit = |p: GmmParams, data: &[f64], d: usize| p.fit(data, d, &mut rng()).map(|_| ());
    assert_eq!(
        fit(GmmParams::new(2), &data, 0),
        Err(GmmError::ZeroDimension)
    );
    assert!(matches!(
        fit(GmmParams::new(0), &data, 2),
        Err(GmmError::InvalidParameter {
            name: "n_components",
            ..
        })
    ));
    assert!(matches!(
        fit(GmmParams::new(2).n_init(0), &data, 2),
        Err(GmmError::InvalidParameter { name: "n_init", .. })
    ));
    for r in [-1e-6, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            fit(GmmParams::new(2).reg_covar(r), &data, 2),
            Err(GmmError::InvalidParameter {
                name: "reg_covar",
                ..
            })
        ));
    }
    assert!(matches!(
        fit(GmmParams::new(2).tol(f64::NAN), &data, 2),
        Err(GmmError::InvalidParameter { name: "tol", .. })
    ));
    assert_eq!(
        fit(GmmParams::new(31), &data, 2),
        Err(GmmError::TooFewSamples {
            n_samples: 30,
            n_components: 31
        })
    );
    assert_eq!(
        fit(GmmParams::new(2), &data[..59], 2),
        Err(GmmError::RaggedData { len: 59, dim: 2 })
    );
    assert_eq!(fit(GmmParams::new(1), &[], 2), Err(GmmError::NoSamples));
    let mut bad = data.clone();
    bad[7] = f64::NAN;
    let e = fit(GmmParams::new(2), &bad, 2).expect_err("NaN");
    assert!(
        matches!(e, GmmError::NonFinite { row: 3, col: 1, .. }),
        "{e}"
    );
    bad[7] = f64::NEG_INFINITY;
    assert!(fit(GmmParams::new(2), &bad, 2).is_err());
}

#[test]
fn singular_covariance_suggests_reg_covar() {
    // Points on a line: the ML covariance is singular; without regularisation it cannot
    // be factored.
    let data: Vec<f64> = (0..50).flat_map(|i| [i as f64, 2.0 * i as f64]).collect();
    let e = GmmParams::new(1)
        .reg_covar(0.0)
        .fit(&data, 2, &mut rng())
        .expect_err("singular");
    assert!(
        matches!(e, GmmError::SingularCovariance { component: 0, .. }),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("reg_covar") && msg.contains("fewer components"),
        "{msg}"
    );
    // The default regularisation fixes it.
    assert!(GmmParams::new(1).fit(&data, 2, &mut rng()).is_ok());
}

#[test]
fn bad_model_parts() {
    let full = CovarianceType::Full;
    let eye = vec![1.0, 0.0, 0.0, 1.0];
    assert_eq!(
        Gmm::from_parts(full, 0, vec![1.0], vec![], vec![]),
        Err(GmmError::ZeroDimension)
    );
    assert!(Gmm::from_parts(full, 2, vec![], vec![], vec![]).is_err());
    assert!(matches!(
        Gmm::from_parts(full, 2, vec![1.0], vec![0.0], eye.clone()),
        Err(GmmError::SizeMismatch {
            what: "means",
            got: 1,
            expected: 2
        })
    ));
    assert!(Gmm::from_parts(full, 2, vec![1.0], vec![0.0; 2], vec![1.0; 3]).is_err());
    assert!(Gmm::from_parts(full, 2, vec![0.6], vec![0.0; 2], eye.clone()).is_err());
    assert!(
        Gmm::from_parts(
            full,
            2,
            vec![1.5, -0.5],
            vec![0.0; 4],
            [eye.clone(), eye.clone()].concat()
        )
        .is_err()
    );
    assert!(Gmm::from_parts(full, 2, vec![1.0], vec![f64::NAN, 0.0], eye.clone()).is_err());
    // Not symmetric, not positive definite, off-diagonal in a diagonal model.
    assert!(Gmm::from_parts(full, 2, vec![1.0], vec![0.0; 2], vec![1.0, 0.5, 0.0, 1.0]).is_err());
    assert!(Gmm::from_parts(full, 2, vec![1.0], vec![0.0; 2], vec![1.0, 2.0, 2.0, 1.0]).is_err());
    assert!(
        Gmm::from_parts(
            CovarianceType::Diagonal,
            2,
            vec![1.0],
            vec![0.0; 2],
            vec![1.0, 0.1, 0.1, 1.0]
        )
        .is_err()
    );
    assert!(Gmm::from_parts(full, 2, vec![1.0], vec![0.0; 2], eye).is_ok());
}

#[test]
fn bad_queries() {
    let g = Gmm::from_parts(
        CovarianceType::Full,
        3,
        vec![1.0],
        vec![0.0; 3],
        vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    )
    .expect("model");
    assert!(matches!(
        g.score_samples(&[1.0, 2.0]),
        Err(GmmError::RaggedData { .. })
    ));
    assert!(g.score_samples(&[1.0, f64::NAN, 0.0]).is_err());
    assert!(g.predict_proba(&[]).is_err());
    for given in [vec![], vec![3], vec![0, 0], vec![0, 1, 2]] {
        assert!(
            matches!(
                g.condition(&given),
                Err(GmmError::InvalidConditioning { .. })
            ),
            "{given:?}"
        );
    }
    let c = g.condition(&[2]).expect("condition");
    assert!(matches!(
        c.predict(&[1.0, 2.0]),
        Err(GmmError::SizeMismatch {
            got: 2,
            expected: 1,
            ..
        })
    ));
    assert!(c.jacobian(&[f64::INFINITY]).is_err());
    assert!(c.mixture_at(&[]).is_err());
}

#[test]
fn bad_selection_and_warm_start() {
    let data = ok_data();
    let p = GmmParams::new(1);
    assert!(
        select_components(
            &p,
            &data,
            None,
            2,
            &[],
            &SelectionCriterion::Bic,
            &mut rng()
        )
        .is_err()
    );
    assert!(
        select_components(
            &p,
            &data,
            None,
            2,
            &[1, 2],
            &SelectionCriterion::ValidationLogLikelihood,
            &mut rng()
        )
        .is_err()
    );
    let (g, _) = p.fit(&data, 2, &mut rng()).expect("fit");
    assert!(matches!(
        p.clone()
            .covariance(CovarianceType::Diagonal)
            .fit_from(&data, &g),
        Err(GmmError::InvalidModel(_))
    ));
    assert!(p.fit_from(&data[..3], &g).is_err());
}

#[test]
fn a_model_file_claiming_a_huge_dimension_is_refused_before_allocating() {
    // dim 10⁹ with one 2-entry mean would reserve 8 GB for the means if the claim were
    // believed; usize::MAX would overflow the size products.
    let file = |dim: &str, means: &str, covs: &str| {
        format!(
            r#"{{"format":"kinedec-gmm","version":1,"covariance_type":"full","dim":{dim},"n_components":1,"weights":[1.0],"means":{means},"covariances":{covs}}}"#
        )
    };
    for dim in ["1000000000", "18446744073709551615"] {
        let e = Gmm::from_json(&file(dim, "[[0.0,0.0]]", "[[[1.0,0.0],[0.0,1.0]]]")).unwrap_err();
        assert!(e.to_string().contains("mean 0 has 2 entries"), "{e}");
        let e = Gmm::from_json(&file(dim, "[[]]", "[[]]")).unwrap_err();
        assert!(e.to_string().contains("has 0 entries"), "{e}");
    }
    assert!(matches!(
        Gmm::from_parts(
            CovarianceType::Full,
            usize::MAX,
            vec![1.0],
            vec![0.0],
            vec![1.0]
        ),
        Err(GmmError::SizeMismatch { what: "means", .. })
    ));
}
