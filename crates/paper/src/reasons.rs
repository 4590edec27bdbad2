//! Why a tool number differs from the paper's: one sentence per check key, printed on
//! the check's line whenever the deviation exceeds [`NOTE_ABOVE`]. The long form of each
//! reason is the named paragraph of `docs/paper.md`; `tests/paper.rs` fails if a row
//! deviates by more than [`NOTE_ABOVE`] without one.

/// Relative deviation above which a check line must carry its reason.
pub const NOTE_ABOVE: f64 = 0.01;

/// The reason the tool's value for `key` differs from the paper's rounded number.
pub fn reason(key: &str) -> Option<&'static str> {
    Some(match key {
        "fig2.eff_dev_rel_hill1938"
        | "fig2.eff_dev_rel_hill1964"
        | "fig2.eff_dev_abs_hill1938"
        | "fig2.eff_dev_abs_hill1964" => {
            "the paper's \"about 10 %\" names neither relative nor absolute nor which Hill curve; \
             all four readings shown (docs/paper.md, Fig. 2, efficiency deviation)"
        }
        "fig5.a_rel" => "the paper rounds A_rel = 0.0989 to 0.1 (docs/paper.md, Fig. 5)",
        "s33.k009.v_rel" => {
            "the paper reads 0.25 l_M,max off its figure; Eq. 11 at 0.2 F_M,0 gives 0.265 (docs/paper.md, Section 3.3)"
        }
        "s33.k009.f_ae_over_f_m" => {
            "the paper's 3.75 follows from its rounded speed 0.25 l_M,max (docs/paper.md, Section 3.3)"
        }
        "s33.k009.se_share_ae" | "s33.k020.se_share_ae" => {
            "exact P_SE / P_AE = kappa / ((1 - kappa) F_AE / F_M); the paper drops the 1 - kappa of dl_AE/dt \
             and uses rounded ratios (docs/paper.md, Section 3.3)"
        }
        "s33.k009.se_share_ae_est" => {
            "the paper's own estimate kappa / (F_AE / F_M), evaluated with the exact F_AE / F_M = 3.68 instead of \
             its rounded 3.75 (docs/paper.md, Section 3.3)"
        }
        _ => return None,
    })
}
