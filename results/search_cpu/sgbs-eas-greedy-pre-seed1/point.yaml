status: done
fingerprint: 6d7f17a74895eac9077509b5e903ae14ef06a9b5baaf2eb8abef222e9726de2d
parameters: 166656
train_seconds: 0
eval_seconds: 4696.722566967
