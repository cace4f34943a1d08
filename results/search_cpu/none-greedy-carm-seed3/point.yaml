status: done
fingerprint: de349135d3ef58c0317ded567f1d9ee8a0305c67e44dcfa7347cabce78bc2410
parameters: 171456
train_seconds: 0
eval_seconds: 2186.760822769
